# cleave-run's tests (included from tests/CMakeLists.txt when the cleave-run target exists):
#  - regression_<name>: every golden trace of traces.txt replays within tolerance (--check);
#  - regression_detects_*: an altered setting makes --check fail at a named step; malformed traces
#    are refused with a message;
#  - scene_<name>: every scene in demos/scenes/ runs headless (shortened) and writes its outputs,
#    which independent readers load back (meshio for OBJ/PLY/VTU, tinygltf for glTF, stb for PNG);
#  - bad_scene_<file>: every scene in tests/scenes_bad/ is refused with exit 2 and a message naming the key.
set(CLEAVE_RUN $<TARGET_FILE:cleave-run>)
set(CLEAVE_SCENES ${PROJECT_SOURCE_DIR}/demos/scenes)
set(CLEAVE_REGRESSION ${CMAKE_CURRENT_SOURCE_DIR})

# --- Golden traces ---------------------------------------------------------------------------------
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/traces.txt CLEAVE_TRACE_LINES REGEX "^[a-z]")
foreach(line ${CLEAVE_TRACE_LINES})
  string(REPLACE " " ";" fields "${line}")
  list(GET fields 0 name)
  list(GET fields 1 scene)
  add_test(NAME regression_${name}
    COMMAND ${CLEAVE_RUN} ${CLEAVE_SCENES}/${scene} --check ${CLEAVE_REGRESSION}/${name}.trace --no-outputs --quiet)
  set_tests_properties(regression_${name} PROPERTIES LABELS regression TIMEOUT 120
    PASS_REGULAR_EXPRESSION "check passed")
endforeach()

add_test(NAME regression_detects_changed_iterations
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 1 "check failed .* step [0-9]+ .*dumbbell"
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/dumbbell_2ring_30it.json --check ${CLEAVE_REGRESSION}/dumbbell_2ring_30it.trace
    --no-outputs --quiet --set bodies[0].settings.iterations=29)
add_test(NAME regression_detects_changed_rigid_velocity
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 1 "check failed .* step [0-9]+ "
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/ball_wall.json --check ${CLEAVE_REGRESSION}/ball_wall.trace
    --no-outputs --quiet --set rigidBodies[1].velocity=[0,0,-24])
add_test(NAME regression_detects_other_scene
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 1 "trace does not fit the scene: .*particles"
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/dumbbell_1ring_30it.json --check ${CLEAVE_REGRESSION}/bunny_ears.trace --no-outputs --quiet)
add_test(NAME regression_refuses_truncated_trace
  COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
    "head -c 5000 ${CLEAVE_REGRESSION}/pile.trace > truncated.trace && ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 2 'does not match its header' ${CLEAVE_RUN} ${CLEAVE_SCENES}/pile.json --check truncated.trace --no-outputs --quiet")
add_test(NAME regression_refuses_foreign_file
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 2 "not a cleave trace"
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/pile.json --check ${CLEAVE_SCENES}/pile.json --no-outputs --quiet)
# Presets: sphere_drop.json says "preset": "balanced" (its trace was recorded with the same values written
# out). Swapping in "accurate" changes the run; "accurate" with iterations and substeps set back to balanced's
# 1 x 3 replays the trace: keys the body writes override the preset (rings and rotation agree for both presets).
add_test(NAME regression_detects_changed_preset
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 1 "check failed .* step [0-9]+ .*sphere"
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/sphere_drop.json --check ${CLEAVE_REGRESSION}/sphere_drop.trace
    --no-outputs --quiet --set bodies[0].preset=accurate)
add_test(NAME regression_explicit_key_overrides_preset
  COMMAND ${CLEAVE_RUN} ${CLEAVE_SCENES}/sphere_drop.json --check ${CLEAVE_REGRESSION}/sphere_drop.trace
    --no-outputs --quiet --set bodies[0].preset=accurate --set bodies[0].settings.iterations=1
    --set bodies[0].settings.substeps=3)
set_tests_properties(regression_explicit_key_overrides_preset PROPERTIES PASS_REGULAR_EXPRESSION "check passed")
set_tests_properties(regression_detects_changed_preset regression_explicit_key_overrides_preset
  PROPERTIES LABELS regression TIMEOUT 120)
set_tests_properties(regression_detects_changed_iterations regression_detects_changed_rigid_velocity
  regression_detects_other_scene regression_refuses_truncated_trace regression_refuses_foreign_file
  PROPERTIES LABELS regression TIMEOUT 120)

# A pinned body can also collide: the pull of the 2-ring dumbbell through the plugin's pins (FractureBody::pin)
# still pins its end and breaks it.
add_test(NAME scene_pinned_body_collides
  COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
    "'${CLEAVE_RUN}' '${CLEAVE_SCENES}/dumbbell_2ring_30it.json' --no-outputs --set bodies[0].collide=true > pinned_collide.log 2>&1 && grep -q 'particles pinned' pinned_collide.log && grep -Eq 'done: 90 frames.* [1-9][0-9]* fracture events' pinned_collide.log")
set_tests_properties(scene_pinned_body_collides PROPERTIES LABELS demos TIMEOUT 120)

# Particles in slabs from a scene ("particleOrder": "slabs"): the dumbbell pull on two threads still
# breaks into two fragments, and the log says how the particles were numbered.
add_test(NAME scene_particle_order_slabs
  COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
    "'${CLEAVE_RUN}' '${CLEAVE_SCENES}/dumbbell_1ring_30it.json' --no-outputs --threads 2 --set bodies[0].particleOrder=slabs > slabs.log 2>&1 && grep -q 'particles in slabs' slabs.log && grep -Eq 'frame 90/90 .* fragments 2 ' slabs.log")
set_tests_properties(scene_particle_order_slabs PROPERTIES LABELS demos TIMEOUT 120)

# Debris from a scene: the ball smashes the wall and the small fragments become plain Bullet rigid bodies
# ("coupling": {"debrisMaxParticles": N}); without the key no fragment is handed off.
add_test(NAME scene_debris_handoff
  COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
    "'${CLEAVE_RUN}' '${CLEAVE_SCENES}/ball_wall.json' --no-outputs --set bodies[0].coupling.debrisMaxParticles=40 > debris.log 2>&1 && grep -Eq 'done: 90 frames.* [1-9][0-9]* debris bodies' debris.log")
add_test(NAME scene_no_debris_by_default
  COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
    "'${CLEAVE_RUN}' '${CLEAVE_SCENES}/ball_wall.json' --no-outputs --frames 30 > no_debris.log 2>&1 && grep -q 'done: 30 frames' no_debris.log && ! grep -q 'debris' no_debris.log")
set_tests_properties(scene_debris_handoff scene_no_debris_by_default PROPERTIES LABELS demos TIMEOUT 180)

# --- Every scene runs and its outputs read back ------------------------------------------------------
find_package(TinyGLTF REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CLEAVE_TEST_STB REQUIRED IMPORTED_TARGET stb)
add_executable(check_gltf_png ${PROJECT_SOURCE_DIR}/tests/demos/check_gltf_png.cpp)
target_link_libraries(check_gltf_png PRIVATE TinyGLTF::TinyGLTF PkgConfig::CLEAVE_TEST_STB)
target_compile_options(check_gltf_png PRIVATE ${CLEAVE_WARNINGS})

file(GLOB CLEAVE_SCENE_FILES CONFIGURE_DEPENDS ${CLEAVE_SCENES}/*.json)
foreach(scene ${CLEAVE_SCENE_FILES})
  get_filename_component(name ${scene} NAME_WE)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/scenes/${name})
  add_test(NAME scene_${name} COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR}
    sh -c "rm -rf '${out}' && '${CLEAVE_RUN}' '${scene}' --frames 10 --out '${out}'")
  set_tests_properties(scene_${name} PROPERTIES LABELS demos TIMEOUT 120 FIXTURES_SETUP scene_${name}_out
    PASS_REGULAR_EXPRESSION "done: 10 frames")
  # Fracture faces must reach the files where the scene breaks within its 10 frames.
  set(expect "")
  if(name STREQUAL "ball_wall" OR name STREQUAL "dumbbell_2ring_30it")
    set(expect --expect-fracture)
  endif()
  add_test(NAME scene_${name}_meshio COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/demos/check_outputs.py ${out} --frames 10 ${expect})
  add_test(NAME scene_${name}_gltf_png COMMAND check_gltf_png ${out} --min-glb 2 --min-png 2)
  set_tests_properties(scene_${name}_meshio scene_${name}_gltf_png PROPERTIES LABELS demos TIMEOUT 60
    FIXTURES_REQUIRED scene_${name}_out)
endforeach()

# --- Bad scenes --------------------------------------------------------------------------------------
file(STRINGS ${PROJECT_SOURCE_DIR}/tests/scenes_bad/expected.txt CLEAVE_BAD_LINES REGEX "^[a-z_0-9]+\\.json\\|")
foreach(line ${CLEAVE_BAD_LINES})
  string(FIND "${line}" "|" bar)
  string(SUBSTRING "${line}" 0 ${bar} file)
  math(EXPR from "${bar} + 1")
  string(SUBSTRING "${line}" ${from} -1 expected)
  get_filename_component(name ${file} NAME_WE)
  add_test(NAME bad_scene_${name} COMMAND ${PROJECT_SOURCE_DIR}/tests/scenes_bad/check_bad_scene.sh ${CLEAVE_RUN}
    ${PROJECT_SOURCE_DIR}/tests/scenes_bad/${file} "${expected}" ${CMAKE_CURRENT_BINARY_DIR}/bad/${name})
  set_tests_properties(bad_scene_${name} PROPERTIES LABELS scenes_bad TIMEOUT 60)
endforeach()

# cleave-dumbbell (the core-only example): refuses what it does not know by name, prints its usage, and a
# short pull writes its outputs.
if(TARGET cleave-dumbbell)
  set(CLEAVE_DUMBBELL $<TARGET_FILE:cleave-dumbbell>)
  add_test(NAME dumbbell_demo_refuses_unknown_argument
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 2 "unknown argument '--bogus'" ${CLEAVE_DUMBBELL} --bogus)
  add_test(NAME dumbbell_demo_refuses_bad_value
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 2 "--rings needs an integer from 1 to 16, got 'x'"
      ${CLEAVE_DUMBBELL} --rings x)
  add_test(NAME dumbbell_demo_help COMMAND ${CLEAVE_DUMBBELL} --help)
  set_tests_properties(dumbbell_demo_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: cleave-dumbbell")
  add_test(NAME dumbbell_demo_writes_outputs
    COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
      "rm -rf dumbbell_demo && '${CLEAVE_DUMBBELL}' --frames 12 --every 5 --out dumbbell_demo > dumbbell_demo.log 2>&1 && grep -q 'done: dumbbell_demo/stats.csv' dumbbell_demo.log && test -s dumbbell_demo/rest.vtu && test -s dumbbell_demo/surface_0011.obj && test $(wc -l < dumbbell_demo/stats.csv) -eq 13")
  set_tests_properties(dumbbell_demo_refuses_unknown_argument dumbbell_demo_refuses_bad_value dumbbell_demo_help
    dumbbell_demo_writes_outputs PROPERTIES LABELS demos TIMEOUT 120)
endif()

# --- Stopping a run ----------------------------------------------------------------------------------
# SIGTERM / SIGINT end cleave-run after a whole frame: whole stats.csv rows, a shorter trace that --check
# replays (pile: 2 substeps a frame, full positions every 7 steps; the dumbbell: 1 substep), exit 143 / 130.
add_test(NAME stop_sigterm_leaves_whole_outputs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_stop.py
  ${CLEAVE_RUN} ${CLEAVE_SCENES}/pile.json ${CMAKE_CURRENT_BINARY_DIR}/stop_term TERM --trace-every 7)
add_test(NAME stop_sigint_leaves_whole_outputs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_stop.py
  ${CLEAVE_RUN} ${CLEAVE_SCENES}/dumbbell_1ring_30it.json ${CMAKE_CURRENT_BINARY_DIR}/stop_int INT)
# --no-outputs writes nothing: no out/<name> appears in the working folder.
add_test(NAME no_outputs_creates_no_folder COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR} sh -c
  "rm -rf no_outputs && mkdir no_outputs && cd no_outputs && '${CLEAVE_RUN}' '${CLEAVE_SCENES}/cantilever.json' --no-outputs --frames 3 --quiet && test -z \"$(ls -A)\"")
set_tests_properties(stop_sigterm_leaves_whole_outputs stop_sigint_leaves_whole_outputs no_outputs_creates_no_folder
  PROPERTIES LABELS demos TIMEOUT 120)

# --- Sizes bounded before the run ----------------------------------------------------------------------
# --frames has the JSON's limit (run_limits.h); outputs estimated above 2 GiB need --allow-large-outputs
# (here OBJ every frame of a million-frame dumbbell pull: refused before any file is written).
add_test(NAME cli_frames_over_the_scene_limit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_fails.sh 2 "--frames.*1000000"
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/cantilever.json --frames 1000001 --no-outputs --quiet)
add_test(NAME outputs_over_the_size_limit_need_a_flag
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_refused_before_writing.sh ${CMAKE_CURRENT_BINARY_DIR}/large_outputs
    "outputs would take about [0-9.]+ [GT]B .obj .1000001 frames.*pass --allow-large-outputs"
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/dumbbell_1ring_30it.json --frames 1000000 --set "outputs={\"obj\": {\"every\": 1}}"
    --out ${CMAKE_CURRENT_BINARY_DIR}/large_outputs --quiet)
add_test(NAME trace_over_the_size_limit_needs_a_flag
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_refused_before_writing.sh ${CMAKE_CURRENT_BINARY_DIR}/large.trace
    "outputs would take about .*trace .*pass --allow-large-outputs"
    ${CLEAVE_RUN} ${CLEAVE_SCENES}/bunny_ears.json --frames 1000000 --no-outputs --record ${CMAKE_CURRENT_BINARY_DIR}/large.trace --quiet)
# Extensions in any case: a scene's TET.OBJ is meshed, its INV.NODE (with INV.ELE) read as TetGen.
add_test(NAME scene_upper_case_extensions COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_upper_case.sh ${CLEAVE_RUN}
  ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/upper)
set_tests_properties(cli_frames_over_the_scene_limit outputs_over_the_size_limit_need_a_flag trace_over_the_size_limit_needs_a_flag
  scene_upper_case_extensions PROPERTIES LABELS scenes_bad TIMEOUT 120)
set_tests_properties(scene_upper_case_extensions PROPERTIES PASS_REGULAR_EXPRESSION "done: 2 frames")

# --- Scenes that run but warn (tests/scenes_warn/) -------------------------------------------------------
# A body Bullet keeps asleep from its first step is said at the end and marked in stats.csv.
add_test(NAME warn_body_asleep_from_the_start COMMAND ${PROJECT_SOURCE_DIR}/tests/scenes_warn/check_warns.sh ${CLEAVE_RUN}
  ${PROJECT_SOURCE_DIR}/tests/scenes_warn/asleep_from_start.json ${CMAKE_CURRENT_BINARY_DIR}/warn_asleep
  "was asleep in Bullet from its first step to the last" sleeping_bodies)
set_tests_properties(warn_body_asleep_from_the_start PROPERTIES LABELS scenes_bad TIMEOUT 60)
