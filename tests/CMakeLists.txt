# Unit tests sit beside their sources as *_test.cpp; end-to-end tests of the command live here.
find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB_RECURSE LCGI_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/lcgi/*_test.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(lcgi_tests ${LCGI_UNIT_TESTS})
target_link_libraries(lcgi_tests PRIVATE lcgi GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(lcgi_tests PRIVATE ${STB_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(lcgi_tests PRIVATE ${LCGI_WARNINGS} ${LCGI_ARCH_FLAGS})
target_compile_definitions(lcgi_tests PRIVATE
  LCGI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LCGI_BINARY="$<TARGET_FILE:lcgi_cli>"
  LCGI_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/work")
add_dependencies(lcgi_tests lcgi_cli)
gtest_discover_tests(lcgi_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The installed package builds and runs a consumer.
add_test(NAME install_consumer
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)

# examples/embed, built against the installed package, prints the irradiance `lcgi probe` computes.
add_test(NAME embed_example
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/embed_example -DLCGI=$<TARGET_FILE:lcgi_cli>
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_example_test.cmake)
set_tests_properties(embed_example PROPERTIES TIMEOUT 600)
