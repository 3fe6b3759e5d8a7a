# Demos. cleave-run: JSON scenes run headless in a Bullet world (demos/scenes/*.json); needs the
# Bullet plugin, nlohmann-json, CLI11, tinygltf, stb and OSMesa (all Debian packages, see scripts/setup).
# cleave-dumbbell: the paper's dumbbell pull without Bullet (core only), kept as the smallest example.
add_executable(cleave-dumbbell dumbbell_pull.cpp)
target_link_libraries(cleave-dumbbell PRIVATE cleave::core)
target_compile_options(cleave-dumbbell PRIVATE ${CLEAVE_WARNINGS})
install(TARGETS cleave-dumbbell RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# cleave-job-system: cleave's TaskSystem over a host's job queue (core only; run as a test).
add_executable(cleave-job-system job_system/main.cpp)
target_link_libraries(cleave-job-system PRIVATE cleave::core Threads::Threads)
target_compile_options(cleave-job-system PRIVATE ${CLEAVE_WARNINGS})

if(NOT TARGET cleave_bullet)
  message(STATUS "cleave-run: not built (needs the Bullet plugin)")
  return()
endif()
find_package(PkgConfig REQUIRED)
find_package(nlohmann_json 3 QUIET)
find_package(CLI11 QUIET)
find_package(TinyGLTF QUIET)
pkg_check_modules(CLEAVE_OSMESA QUIET IMPORTED_TARGET osmesa)
pkg_check_modules(CLEAVE_STB QUIET IMPORTED_TARGET stb)
if(NOT nlohmann_json_FOUND OR NOT CLI11_FOUND OR NOT TinyGLTF_FOUND OR NOT CLEAVE_OSMESA_FOUND OR NOT CLEAVE_STB_FOUND)
  message(WARNING "cleave-run: not built: needs nlohmann-json3-dev, libcli11-dev, libtinygltf-dev, libosmesa6-dev, "
                  "libstb-dev (run scripts/setup)")
  return()
endif()

# The scene code cleave-run and cleave-view share (parser, Bullet world, traces, writers): everything in
# run/ but the program and its OSMesa renderer (OSMesa and a windowed OpenGL do not mix in one program).
file(GLOB CLEAVE_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/run/*.cpp)
list(REMOVE_ITEM CLEAVE_SCENE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/run/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/run/render_osmesa.cpp)
add_library(cleave_scene STATIC ${CLEAVE_SCENE_SOURCES})
target_include_directories(cleave_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/run)
target_link_libraries(cleave_scene PUBLIC cleave::bullet nlohmann_json::nlohmann_json PRIVATE TinyGLTF::TinyGLTF
  PkgConfig::CLEAVE_STB)
target_compile_options(cleave_scene PRIVATE ${CLEAVE_WARNINGS})

add_executable(cleave-run run/main.cpp run/render_osmesa.cpp)
target_link_libraries(cleave-run PRIVATE cleave_scene CLI11::CLI11 PkgConfig::CLEAVE_OSMESA)
target_compile_options(cleave-run PRIVATE ${CLEAVE_WARNINGS})
install(TARGETS cleave-run RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# cleave-view: the interactive viewer (GLFW + OpenGL 3.3 core), optional.
find_package(glfw3 3.3 QUIET)
find_package(OpenGL QUIET COMPONENTS OpenGL)
if(NOT glfw3_FOUND OR NOT OpenGL_OpenGL_FOUND)
  message(STATUS "cleave-view: not built (needs libglfw3-dev and libgl-dev; run scripts/setup)")
  return()
endif()
file(GLOB CLEAVE_VIEW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/view/*.cpp)
add_executable(cleave-view ${CLEAVE_VIEW_SOURCES})
target_link_libraries(cleave-view PRIVATE cleave_scene CLI11::CLI11 glfw OpenGL::OpenGL PkgConfig::CLEAVE_STB)
target_compile_options(cleave-view PRIVATE ${CLEAVE_WARNINGS})
install(TARGETS cleave-view RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
