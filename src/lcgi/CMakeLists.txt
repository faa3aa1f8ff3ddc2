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

# Built-in scenes: scenes/*.json embedded as string literals at build time (the JSON files stay the
# one source), and the default mesh folder (<project root>/../shared/meshes) for "$MESH_DIR/" paths.
file(GLOB LCGI_SCENE_JSON CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/*.json)
set(LCGI_BUILTIN_SCENES_CPP ${CMAKE_CURRENT_BINARY_DIR}/builtinscenes_data.cpp)
add_custom_command(
  OUTPUT ${LCGI_BUILTIN_SCENES_CPP}
  COMMAND ${CMAKE_COMMAND} -DSCENES_DIR=${PROJECT_SOURCE_DIR}/scenes
          -DOUTPUT=${LCGI_BUILTIN_SCENES_CPP} -P ${CMAKE_CURRENT_SOURCE_DIR}/scene/embedscenes.cmake
  DEPENDS ${LCGI_SCENE_JSON} ${CMAKE_CURRENT_SOURCE_DIR}/scene/embedscenes.cmake
  COMMENT "Embedding scenes/*.json"
  VERBATIM)
target_sources(lcgi PRIVATE ${LCGI_BUILTIN_SCENES_CPP})
target_compile_definitions(lcgi PRIVATE
  LCGI_DEFAULT_MESH_DIR="${PROJECT_SOURCE_DIR}/../shared/meshes")
