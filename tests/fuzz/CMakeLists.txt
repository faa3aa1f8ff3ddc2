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
# The targets that reach assimp's OBJ importer serve its 16 MiB stream buffer from one resident
# block under ASan (resident_buffer.cpp says why); that replaces operator new, which needs the
# shared ASan runtime (found through the rpath). It must be the first library loaded, which the
# driver breaks with -fsanitize=fuzzer at link time (it names libstdc++ first), so libFuzzer's
# archive is linked by hand instead.
if(LCGI_SANITIZE MATCHES "address")
  foreach(file asan_runtime libclang_rt.asan-x86_64.so fuzzer_archive libclang_rt.fuzzer-x86_64.a)
    if(file MATCHES "^lib")
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${file}
                      OUTPUT_VARIABLE ${var} OUTPUT_STRIP_TRAILING_WHITESPACE)
    else()
      set(var ${file})
    endif()
  endforeach()
  get_filename_component(asan_runtime_dir "${asan_runtime}" DIRECTORY)
  foreach(name scene_json mesh)
    target_sources(lcgi_fuzz_${name} PRIVATE resident_buffer.cpp)
    get_target_property(options lcgi_fuzz_${name} LINK_OPTIONS)
    list(REMOVE_ITEM options -fsanitize=fuzzer)
    set_target_properties(lcgi_fuzz_${name} PROPERTIES LINK_OPTIONS "${options};-shared-libasan")
    target_link_libraries(lcgi_fuzz_${name} PRIVATE
      "-Wl,--whole-archive" "${fuzzer_archive}" "-Wl,--no-whole-archive" ${CMAKE_DL_LIBS})
    set_property(TARGET lcgi_fuzz_${name} APPEND PROPERTY BUILD_RPATH "${asan_runtime_dir}")
  endforeach()
endif()
