# The lcgi library: every .cpp under src/lcgi except the app and the *_test.cpp unit tests.
file(GLOB_RECURSE LCGI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER LCGI_SOURCES EXCLUDE REGEX "/app/|_test\\.cpp$")
add_library(lcgi STATIC ${LCGI_SOURCES})
add_library(lcgi::lcgi ALIAS lcgi)
target_include_directories(lcgi PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(lcgi PRIVATE ${STB_INCLUDE_DIR})
target_link_libraries(lcgi PUBLIC TBB::tbb
  PRIVATE embree assimp::assimp OpenEXR::OpenEXR nlohmann_json::nlohmann_json Qhull::qhull_r
          roaring::roaring)
target_compile_options(lcgi PRIVATE ${LCGI_WARNINGS} ${LCGI_ARCH_FLAGS})
set_target_properties(lcgi PROPERTIES POSITION_INDEPENDENT_CODE ON)
