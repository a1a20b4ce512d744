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
