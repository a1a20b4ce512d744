# divcamd as a process, with the stand-ins of its peers: systemd's notify socket and
# shared-memory consumers in other processes.
add_test(NAME e2e.NotifyProtocol
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/notify_test.py $<TARGET_FILE:divcamd>
                 ${CMAKE_CURRENT_BINARY_DIR}/notify)
set_tests_properties(e2e.NotifyProtocol PROPERTIES LABELS e2e TIMEOUT 120)
add_test(NAME e2e.DaemonOnReplayedRecording
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon_e2e_test.py
                 $<TARGET_FILE:divcam-tool> $<TARGET_FILE:divcamd> ${CMAKE_CURRENT_BINARY_DIR}/daemon)
set_tests_properties(e2e.DaemonOnReplayedRecording PROPERTIES LABELS e2e TIMEOUT 900)
# The consumer SDK installed (cmake --install into a temporary prefix), the example
# consumers built against it and the Python package in a venv, reading a running divcamd.
add_test(NAME e2e.ConsumerSdk
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/consumer_sdk_test.py
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} $<TARGET_FILE:divcamd>
                 ${CMAKE_CURRENT_BINARY_DIR}/sdk ${CMAKE_C_COMPILER} $<BOOL:${DIVCAM_SANITIZE}>)
set_tests_properties(e2e.ConsumerSdk PROPERTIES LABELS e2e TIMEOUT 300)
# `divcam record shm:NAME` on a running divcamd, read back with PyPI's mcap, and its
# failures (no segment, divcamd stopping mid-recording).
add_test(NAME e2e.RecordSharedMemory
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/shm_record_test.py
                 $<TARGET_FILE:divcam-tool> $<TARGET_FILE:divcamd> ${CMAKE_CURRENT_BINARY_DIR}/shm-record
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(e2e.RecordSharedMemory PROPERTIES LABELS e2e TIMEOUT 300)
# divcamd's live page in headless chromium: the screenshot shows the undistorted stream
# (skipped when chromium is not installed).
add_test(NAME e2e.LivePageInBrowser
         COMMAND ${DIVCAM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser_view_test.py
                 $<TARGET_FILE:divcam-tool> $<TARGET_FILE:divcamd> ${CMAKE_CURRENT_BINARY_DIR}/browser)
set_tests_properties(e2e.LivePageInBrowser PROPERTIES LABELS e2e TIMEOUT 300 SKIP_RETURN_CODE 77)
