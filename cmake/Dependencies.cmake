# Every third-party library comes from Debian's packages (scripts/setup installs them).
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(assimp REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Qhull REQUIRED)
find_package(roaring REQUIRED)
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb REQUIRED)

set(LCGI_WARNINGS -Wall -Wextra -Wno-missing-field-initializers)
if(LCGI_WERROR)
  list(APPEND LCGI_WARNINGS -Werror)
endif()
set(LCGI_ARCH_FLAGS "")
if(LCGI_NATIVE)
  set(LCGI_ARCH_FLAGS -march=native)
endif()
# Nothing reads errno after a maths call; without this GCC cannot vectorise loops with sqrt.
list(APPEND LCGI_ARCH_FLAGS -fno-math-errno)
# Clang contracts a * b + c into FMAs in scalar code (on: within one expression; fast: also
# after inlining), and then the scalar bounds differ from the 16-lane ones, whose FMAs are
# explicit intrinsics, by 0.5% in a cancelling case (Bounds.SixteenLanesMatchScalar,
# docs/testing.md). GCC builds pass as they are (its default, fast) and stay so.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  list(APPEND LCGI_ARCH_FLAGS -ffp-contract=off)
endif()
if(LCGI_SANITIZE)
  add_compile_options(-fsanitize=${LCGI_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${LCGI_SANITIZE})
endif()
