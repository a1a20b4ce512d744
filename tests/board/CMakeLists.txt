# apriltag_to_image (the library's own tag renderer, the reference for the patterns)
# returns an image_u8_t that only libapriltag-utils can free.
find_library(APRILTAG_UTILS_LIBRARY apriltag-utils REQUIRED)
divcam_tests(board DEPS ${APRILTAG_UTILS_LIBRARY})
