# The include layering: every `#include "divcam/X/..."` along a declared dependency
# (scripts/check-includes), and the check itself on trees made to break it.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering.Includes COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/check-includes ${PROJECT_SOURCE_DIR})
add_test(NAME layering.CheckIncludesCatchesWrongWayIncludes
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_includes_test.py)
set_tests_properties(layering.Includes layering.CheckIncludesCatchesWrongWayIncludes PROPERTIES LABELS layering)
