find_program(SYSTEMD_ANALYZE systemd-analyze REQUIRED)
add_test(NAME systemd.UnitVerifies
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify-unit.sh
                 ${PROJECT_SOURCE_DIR}/systemd/divcam@.service $<TARGET_FILE:divcamd>)
set_tests_properties(systemd.UnitVerifies PROPERTIES LABELS systemd)
add_test(NAME systemd.UnitExposure
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit-exposure.sh
                 ${PROJECT_SOURCE_DIR}/systemd/divcam@.service $<TARGET_FILE:divcamd> 2.5)
set_tests_properties(systemd.UnitExposure PROPERTIES LABELS systemd SKIP_RETURN_CODE 77)
