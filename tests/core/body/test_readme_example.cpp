// The README's "Using the core" example, compiled and run as a test so it cannot rot.
#include <gtest/gtest.h>

#include "cleave/body.h"
#include "cleave/mesh_generators.h"
#include "mesh_checks.h"

TEST(ReadmeExample, RunsAsWritten) {
  // --- README begin ---
  auto mesh  = cleave::makePaperDumbbell();                       // or readTetMeshFile("x.msh"), tetrahedralizeSurface(...)
  auto asset = cleave::cookBody(mesh.value(), {.density = 1000, .rings = 2});  // kg/m³; cluster size in edge hops
  cleave::BodySettings settings;                                  // defaults and units documented in settings.h
  settings.iterations = 2;                                        // passes per solve
  settings.substeps = 5;                                          // solves of dt/5: stiffer per ms than more passes
  settings.fracture.enabled = true;
  auto body = cleave::Body::create(asset.value(), settings).value();
  body.pin(0);                                                    // pinned / kinematically driven particles
  for (int k = 0; k < 60; ++k) body.step(1.0 / 60);               // seconds
  const cleave::BodySurface& s = body.surface();                  // closed surface per fragment, faces tagged
  // --- README end ---
  EXPECT_EQ(body.stepCount(), 60);
  EXPECT_FALSE(body.isFrozen());
  EXPECT_GT(s.triangles.size(), 0u);
  EXPECT_GE(s.fragmentCount, 1);
  cleave::expectClosedFragments(s);  // the comment's promise: a closed surface per fragment
}
