# cleave-view's tests: its pure parts as GoogleTest programs (input scripts, the orbit camera), and the
# viewer itself under a virtual X server (Debian's xvfb-run, llvmpipe OpenGL) driven by input scripts.
foreach(name input_script orbit_camera)
  add_executable(test_${name} test_${name}.cpp ${PROJECT_SOURCE_DIR}/demos/view/${name}.cpp)
  target_link_libraries(test_${name} PRIVATE cleave_scene cleave_test_main GTest::gtest)
  target_include_directories(test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/demos/view)
  target_compile_options(test_${name} PRIVATE ${CLEAVE_WARNINGS})
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS demos)
endforeach()

set(CLEAVE_VIEW_CHECK /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_viewer.py)
set(CLEAVE_VIEW $<TARGET_FILE:cleave-view>)
set(CLEAVE_RUN $<TARGET_FILE:cleave-run>)
set(CLEAVE_SCENES ${PROJECT_SOURCE_DIR}/demos/scenes)
set(CLEAVE_VIEW_OUT ${CMAKE_CURRENT_BINARY_DIR})

# Acceptance 1: on ball_wall.json with the scene's own ball parked away, a click shoots a ball that breaks
# the wall (the control run without the click leaves it whole).
add_test(NAME viewer_click_shoots_and_breaks_wall
  COMMAND ${CLEAVE_VIEW_CHECK} shot ${CLEAVE_VIEW} ${CLEAVE_RUN} ${CLEAVE_SCENES}/ball_wall.json ${CLEAVE_VIEW_OUT}/shot_wall
    60 320 240 --set rigidBodies[1].velocity=[0,0,0] --set rigidBodies[1].position=[4,0.25,4])
# The same at another ring size (the wall cooked 2-ring) and on another mesh (a capsule lying on the ground).
# The capsule takes two core substeps: at one, its 1-ring clusters at 10 passes per 1/120 s step ring while it
# lies on its line of bottom particles (σ₁ − 1 up to 0.25, 0.05 after 1 s) and it cracks without the click;
# at two, 0.039 (docs/coupling.md, "Making it the default").
# The 2-ring wall takes the shot at 1.25³ × the viewer's speed (49 m/s): since makeBox mirrors its cubes'
# split (docs/coupling.md, "A standing wall") it stays whole at 25, 31 and 39 m/s, and at 25 m/s with 2–8 ×
# the ball's mass.
set(CLEAVE_PARKED_BALL --set rigidBodies[1].velocity=[0,0,0] --set rigidBodies[1].position=[4,0.25,4])
add_test(NAME viewer_click_shoots_and_breaks_wall_2ring
  COMMAND ${CLEAVE_VIEW_CHECK} shot ${CLEAVE_VIEW} ${CLEAVE_RUN} ${CLEAVE_SCENES}/ball_wall.json ${CLEAVE_VIEW_OUT}/shot_wall2
    40 320 240 = = = ${CLEAVE_PARKED_BALL} --set bodies[0].rings=2)
add_test(NAME viewer_click_shoots_and_breaks_capsule
  COMMAND ${CLEAVE_VIEW_CHECK} shot ${CLEAVE_VIEW} ${CLEAVE_RUN} ${CLEAVE_SCENES}/ball_wall.json ${CLEAVE_VIEW_OUT}/shot_capsule
    40 320 240 ${CLEAVE_PARKED_BALL}
    "--set" "bodies[0].mesh={\"generator\":\"capsule\",\"radius\":0.3,\"length\":1.2,\"cellSize\":0.1}"
    --set bodies[0].position=[0,0.31,0] "--set" "bodies[0].rotation={\"axis\":[0,0,1],\"degrees\":90}"
    --set bodies[0].settings.substeps=2)

# Acceptance 2: sessions recorded in the viewer replay with cleave-run --check, on three scenes (a wall hit
# by Bullet balls, 1-ring; the bunny, a mesh file; the paper's dumbbell, 2-ring, pinned and stepped
# beside the world).
foreach(scene ball_wall bunny_ears dumbbell_2ring_30it)
  add_test(NAME viewer_session_replays_${scene}
    COMMAND ${CLEAVE_VIEW_CHECK} session ${CLEAVE_VIEW} ${CLEAVE_RUN} ${CLEAVE_SCENES}/${scene}.json
      ${CLEAVE_VIEW_OUT}/session_${scene} ${CMAKE_CURRENT_SOURCE_DIR}/${scene}.script 30)
endforeach()

set_tests_properties(viewer_click_shoots_and_breaks_wall viewer_click_shoots_and_breaks_wall_2ring
  viewer_click_shoots_and_breaks_capsule
  viewer_session_replays_ball_wall viewer_session_replays_bunny_ears viewer_session_replays_dumbbell_2ring_30it
  PROPERTIES LABELS viewer TIMEOUT 120)

# The interactive loop (real-time pacing, slow motion on) runs under Xvfb until a scripted esc quits it; a
# bad script is refused before any window opens, naming its line; without a display the viewer says so.
set(CLEAVE_CHECK_FAILS ${PROJECT_SOURCE_DIR}/tests/regression/check_fails.sh)
add_test(NAME viewer_interactive_loop_quits_on_esc
  COMMAND xvfb-run -a ${CLEAVE_VIEW} ${CLEAVE_SCENES}/ball_wall.json --script ${CMAKE_CURRENT_SOURCE_DIR}/quit.script
    --session ${CLEAVE_VIEW_OUT}/quit)
add_test(NAME viewer_refuses_bad_script
  COMMAND ${CLEAVE_CHECK_FAILS} 2 "bad.script:2: unknown action \"jump\""
    ${CLEAVE_VIEW} ${CLEAVE_SCENES}/ball_wall.json --script ${CMAKE_CURRENT_SOURCE_DIR}/bad.script --frames 5)
add_test(NAME viewer_without_display_says_so
  COMMAND ${CMAKE_COMMAND} -E env --unset=DISPLAY --unset=WAYLAND_DISPLAY
    ${CLEAVE_CHECK_FAILS} 3 "cannot start GLFW" ${CLEAVE_VIEW} ${CLEAVE_SCENES}/ball_wall.json --frames 5)
set_tests_properties(viewer_interactive_loop_quits_on_esc viewer_refuses_bad_script viewer_without_display_says_so
  PROPERTIES LABELS viewer TIMEOUT 120)
