# The installed package works for an outside project (issue: foundation §1).
set(link_flags "")
if(SPIR_SANITIZE)
  set(link_flags "-fsanitize=${SPIR_SANITIZE}")
endif()
add_test(NAME Package.ConsumerBuildsAgainstInstalledPackage
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DPROJECT_DIR=${CMAKE_CURRENT_SOURCE_DIR}/project
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX=${CMAKE_CXX_COMPILER}
    -DLINK_FLAGS=${link_flags}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run.cmake)
set_tests_properties(Package.ConsumerBuildsAgainstInstalledPackage PROPERTIES
  TIMEOUT 600)
