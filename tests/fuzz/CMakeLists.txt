# libFuzzer targets (clang only), built when LCGI_FUZZ=ON: configure with
#   -DLCGI_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ -DLCGI_SANITIZE=address,undefined
# scripts/sanitize builds and runs them; docs/testing.md says how to run them long.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "LCGI_FUZZ=ON needs clang: -DCMAKE_CXX_COMPILER=clang++")
endif()
# Coverage feedback from the library the targets exercise (the unit tests link it as well:
# the sanitizer runtimes define the coverage callbacks).
target_compile_options(lcgi PRIVATE -fsanitize=fuzzer-no-link)
foreach(name scene_json mesh cache)
  add_executable(lcgi_fuzz_${name} ${name}_fuzz.cpp)
  target_link_libraries(lcgi_fuzz_${name} PRIVATE lcgi)
  target_compile_options(lcgi_fuzz_${name} PRIVATE -fsanitize=fuzzer ${LCGI_WARNINGS})
  target_link_options(lcgi_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(lcgi_fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endforeach()
