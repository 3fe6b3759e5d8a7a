# Soak program (always built with the plugin): repeated ball impacts on a fracturing body; see soak.cpp.
# CTest runs a short version; scripts/soak runs the full 20,000 steps. The short run's first quarter (after
# the one-lifetime warm-up) must hold several lifetimes for the heap to reach its working size, whose peak
# follows the fragment count: with particle contacts, at 2,000 steps (one lifetime) the peaks rose 14.7 →
# 15.5 → 15.7 → 15.8 MiB (+7.4 %); at 4,000 +1.7 % (+8.0 % after a small change of the contacts); at 8,000
# (seven) +0.2 % (+1.8 %). Since makeBox mirrors its cubes' split, 8,000 steps gave 14.4 → 14.7 → 15.0 →
# 15.2 MiB (+5.5 %) in two runs while 12,000 gave −0.2 %, 16,000 +2.1 % and 24,000 +1.3 % (flat quarters,
# 14.8–15.4 MiB): the peak wanders by ±2 % and eleven lifetimes in the first quarter catch it.
if(TARGET cleave_bullet)
  add_executable(cleave_soak soak.cpp)
  target_link_libraries(cleave_soak PRIVATE cleave::bullet cleaveBullet::SoftBody)  # the tests' world (btSoftRigidDynamicsWorld)
  target_include_directories(cleave_soak PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../plugin ${PROJECT_SOURCE_DIR}/core/src)
  target_compile_options(cleave_soak PRIVATE ${CLEAVE_WARNINGS})
  add_test(NAME soak_short COMMAND cleave_soak --steps 12000 --lifetime 250)
  set_tests_properties(soak_short PROPERTIES LABELS "soak;plugin" TIMEOUT 600)
endif()
