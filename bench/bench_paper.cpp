// cleave-bench-paper: the paper's scenes with per-phase times, and the Bullet peers on the same meshes in
// the same process, giving targets T1–T5 and T8 (listed in docs/performance.md).
//
//   dumbbell pull (1-ring 30 it, 2-ring 30 it, 1-ring 5 it; particles in slabs, ParticleOrder::Slabs)
//     | btSoftBody 30 it, 5 it | btDeformableBody
//   dumbbell pull 1-ring 30 it on 2 threads (T5)
//   pinned dumbbell sagging under gravity: the peers' validity check (they must really move)
//   falling sphere and bunny through the Bullet plugin (FractureBody) | btSoftBody on the bunny (T8)
//
// usage: cleave-bench-paper --out DIR [--steps N]   (N timed steps per run after one warm-up step)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletDynamics/ConstraintSolver/btSequentialImpulseConstraintSolver.h>

#include "bullet_peers.h"
#include "cleave/bullet/fracture_body.h"
#include "cleave/thread_pool.h"
#include "harness.h"
#include "scenes.h"
#include "step_log.h"

using namespace cleave;
using namespace cleave::bench;

namespace {

struct CleaveRun {
  StepLog log;
  int particles = 0, clusters = 0, fractureStep = -1, fragments = 0, groups = 0;
  double initialSurfaceMs = 0;  // the warm-up step: the first step also builds the surface
  double prepareMs = 0;         // Body::prepareFracture at load (the dumbbell pulls; 0 where not called)
};

// The dumbbell pull on the core alone, one step at a time so that two runs can be interleaved step by
// step (a ratio of two interleaved runs sees the same machine load; back-to-back runs here differed by
// 2x while others compiled). Step 0 is the warm-up (it builds the initial surface); later steps are
// timed, including the fracture steps (the pull breaks the bar within ~10 steps).
class DumbbellStepper {
 public:
  DumbbellStepper(int rings, int iterations, TaskSystem& tasks, Csv* perStep, std::string label)
      : body_(Body::create(cookBody(paperDumbbell(), CookSettings{.density = 1000, .rings = rings,
                                                                  .particleOrder = ParticleOrder::Slabs})
                               .value(),
                           dumbbellPullSettings(iterations))
                  .value()),
        tasks_(tasks), perStep_(perStep), label_(std::move(label)) {
    pinDumbbellPull(body_);
    // At load, as the API asks of a frame-budgeted host: the crack geometry is built here, not in the
    // first fracture step (its cost is reported as prepare_ms).
    const double t0 = nowMs();
    body_.prepareFracture();
    run.prepareMs = nowMs() - t0;
    run.particles = body_.particleCount();
    run.clusters = body_.clusters().count();
  }
  void step(int k) {
    const double t0 = nowMs();
    body_.step(1.0 / 60, tasks_);
    LoggedStep s{nowMs() - t0, body_.lastStepStats(), 0};
    int groups = 0;
    body_.particleGroupIds(&groups);  // outside the timed region
    if (groups >= 2 && run.fractureStep < 0) run.fractureStep = k;
    run.groups = groups;
    run.fragments = body_.surfaceFragmentCount();
    if (k == 0) {
      run.initialSurfaceMs = s.totalMs;
      return;
    }
    run.log.add(s);
    if (perStep_)
      perStep_->row(fmt("%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d,%.4f", label_.c_str(), k, s.totalMs,
                        s.core.predictMs, s.core.shapeMatchingMs, s.core.fractureDetectionMs, s.core.splittingMs,
                        s.core.fractureVerticesMs, s.core.surfaceRebuildMs, s.core.clustersSplit, groups,
                        s.surfaceShare()));
  }
  CleaveRun run;

 private:
  Body body_;
  TaskSystem& tasks_;
  Csv* perStep_;
  std::string label_;
};

// Runs the pull; `between(k)` (if set) runs after each step, untimed: the interleaved partner.
CleaveRun runDumbbell(int rings, int iterations, int steps, TaskSystem& tasks, Csv* perStep, const std::string& label,
                      const std::function<void(int)>& between = {}) {
  DumbbellStepper s(rings, iterations, tasks, perStep, label);
  for (int k = 0; k <= steps; ++k) {
    s.step(k);
    if (between) between(k);
  }
  return s.run;
}

struct PeerRun {
  Summary time;
  PeerCheck check;
  double sag = 0;  // m, for the sag scene
};

PeerSetup dumbbellPeerSetup(int iterations, bool pull) {
  const TetMesh& mesh = paperDumbbell();
  PeerSetup p;
  p.totalMass = cookBody(mesh, {}).value()->totalMass;
  p.iterations = iterations;
  p.role.resize(mesh.vertexCount());
  for (int i = 0; i < mesh.vertexCount(); ++i) {
    const int role = dumbbellRole(mesh.rest[i]);
    p.role[i] = pull ? role : (role > 0 ? 1 : 0);
  }
  if (pull) {
    p.gravity.setZero();
    p.drivenVelocity = Vec3(0, -kPullSpeed, 0);
  }
  return p;
}

// Mean y displacement of the bottom ball's nodes (m, positive = down).
double bottomSag(const Peer& peer, const TetMesh& mesh) {
  double sum = 0;
  int n = 0;
  for (int i = 0; i < mesh.vertexCount(); ++i)
    if (dumbbellRole(mesh.rest[i]) < 0) {
      sum += mesh.rest[i].y() - peer.node(i).y();
      ++n;
    }
  return n ? sum / n : 0;
}

// Motion checks: a peer row is valid only if the peer did what its scene asks (a body that sleeps or
// collapses invalidates the row; docs/performance.md lists the checks), beyond PeerCheck's generic ones.
//   sag:  the pinned dumbbell's bottom ball sags by a plausible, non-zero amount under gravity;
//   pull: the free nodes (bar, between the held and the driven ball) move down by a fraction of the
//         driven ball's travel strictly between 0.1 and 0.9: an elastic bar stretched between a fixed
//         and a moving end lies in between (about half), ~0 means the pull never reached the bar,
//         ~1 that the bar came off the held ball;
//   drop: the body fell and rests on the ground (lowest node within 5 cm of y = 0, from above or below).
void checkSag(PeerRun& r) {
  r.check.motion = r.sag;
  if (!(r.sag > 1e-5 && r.sag < 0.3)) r.check.motionProblem = fmt("bottom ball sagged %.3g m (plausible: 1e-5..0.3 m)", r.sag);
}
void checkPull(PeerRun& r, const Peer& peer) {
  const TetMesh& mesh = paperDumbbell();
  double sum = 0;
  int n = 0;
  for (int i = 0; i < mesh.vertexCount(); ++i)
    if (dumbbellRole(mesh.rest[i]) == 0) {
      sum += mesh.rest[i].y() - peer.node(i).y();
      ++n;
    }
  const double fraction = n && r.sag > 0 ? sum / n / r.sag : 0;
  r.check.motion = fraction;
  if (!(fraction > 0.1 && fraction < 0.9))
    r.check.motionProblem = fmt("free nodes moved %.3g of the driven ball's %.3g m (plausible: 0.1..0.9)", fraction, r.sag);
}
void checkDrop(PeerRun& r, const Peer& peer, const TetMesh& mesh, double height) {
  double startLowest = 1e300, lowest = 1e300;
  for (int i = 0; i < mesh.vertexCount(); ++i) {
    startLowest = std::min(startLowest, mesh.rest[i].y() + height);
    lowest = std::min(lowest, peer.node(i).y());
  }
  r.check.motion = lowest;
  if (!(std::fabs(lowest) < 0.05) || !(startLowest - lowest > 0.5 * startLowest))
    r.check.motionProblem = fmt("lowest node from %.3g m to %.3g m (must fall and rest on the ground at 0)", startLowest, lowest);
}

PeerRun runPeer(std::unique_ptr<Peer> peer, int warmup, int steps, bool pull) {
  PeerRun run;
  std::vector<double> ms;
  for (int k = 0; k < warmup + steps; ++k) {
    const double t = peer->step(1.0 / 60);
    if (k >= warmup) ms.push_back(t);
  }
  run.time = summarize(ms);
  run.check = peer->check();
  run.check.expectedSteps = warmup + steps;
  run.sag = bottomSag(*peer, paperDumbbell());
  if (pull) checkPull(run, *peer);
  else checkSag(run);
  return run;
}

// A Bullet world with a static ground box (top face y = 0), for the plugin scenes.
struct RigidWorld {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btBoxShape groundShape{btVector3(5, 0.5, 5)};
  std::unique_ptr<btRigidBody> ground;
  RigidWorld() {
    world.setGravity(btVector3(0, btScalar(-9.81), 0));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, &groundShape);
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(btVector3(0, -0.5, 0));
    ground = std::make_unique<btRigidBody>(info);
    world.addRigidBody(ground.get());
  }
  ~RigidWorld() { world.removeRigidBody(ground.get()); }
};

// A body dropped onto the ground through the plugin; the whole world step is timed, the core's phases
// come from the body's last step, and "Bullet" is the rest.
CleaveRun runPluginDrop(const TetMesh& mesh, int rings, int iterations, double height, int steps,
                        const std::function<void(int)>& between = {}) {
  auto asset = cookBody(mesh, CookSettings{.density = 1000, .rings = rings}).value();
  BodySettings s;
  s.iterations = iterations;
  s.rotationMethod = RotationMethod::WarmQuaternion;
  s.fracture.enabled = true;
  bullet::BulletCouplingSettings c;
  c.sleeping = false;  // a sleeping body costs nothing: keep it simulated, like the peer
  btTransform start = btTransform::getIdentity();
  start.setOrigin(btVector3(0, btScalar(height), 0));
  RigidWorld w;
  auto body = bullet::FractureBody::create(asset, s, c, start).value();
  body->addToWorld(&w.world);
  CleaveRun run;
  run.particles = body->particleCount();
  run.clusters = body->body().clusters().count();
  for (int k = 0; k <= steps; ++k) {
    const double t0 = nowMs();
    w.world.stepSimulation(btScalar(1.0 / 60), 1, btScalar(1.0 / 60));
    LoggedStep st{nowMs() - t0, body->body().lastStepStats(), 0};
    const StepStats& p = st.core;
    st.bulletMs = std::max(0.0, st.totalMs - (p.predictMs + p.shapeMatchingMs + p.fractureDetectionMs + p.splittingMs +
                                              p.fractureVerticesMs + p.surfaceRebuildMs));
    if (body->particleGroupCount() >= 2 && run.fractureStep < 0) run.fractureStep = k;
    if (between) between(k);
    if (k == 0) {
      run.initialSurfaceMs = st.totalMs;
      continue;
    }
    run.log.add(st);
  }
  run.fragments = body->body().surfaceFragmentCount();
  run.groups = body->particleGroupCount();
  body->removeFromWorld();
  return run;
}

std::string targetRow(const char* id, const char* measure, double value, const char* target, bool met) {
  return fmt("%s,%s,%.4g,%s,%s", id, measure, value, target, met ? "yes" : "no");
}

}  // namespace

int main(int argc, char** argv) {
  checkArgs(argc, argv, "the paper's scenes with per-phase times and the Bullet peers (targets T1-T5, T8)",
            {{"--out", ArgKind::Text, "directory for the CSVs (bench/results/local)"},
             {"--steps", ArgKind::Int, "timed steps per run after one warm-up step (120)"}});
  const std::string out = argString(argc, argv, "--out", "bench/results/local");
  const int steps = argInt(argc, argv, "--steps", 120);
  ThreadPoolTaskSystem pool(2);  // before pinning: its worker keeps the whole CPU mask (see pinCallingThread)
  std::printf("main thread pinned to CPU %d\n", pinCallingThread());

  Csv scenes(out + "/paper_scenes.csv",
             "cleave paper scenes: step time (ms) median/p10/p90/max over the timed steps and median per phase; "
             "surface share = (splitting + fracture vertices + surface rebuild) / step; fracture_step = first step "
             "with two particle groups (-1: none); prepare_ms = Body::prepareFracture at load (dumbbell pulls); "
             "the dumbbell pulls' particles are numbered in slabs (ParticleOrder::Slabs)",
             "scene,rings,iterations,rotation,threads,particles,clusters,steps," + StepLog::header() +
                 ",first_step_ms,fracture_step,particle_groups,surface_fragments,prepare_ms");
  Csv perStep(out + "/dumbbell_steps.csv", "every timed step of the dumbbell pulls (ms)",
              "config,step,total_ms,predict_ms,shape_matching_ms,fracture_detection_ms,splitting_ms,"
              "fracture_vertices_ms,surface_rebuild_ms,clusters_split,particle_groups,surface_share");
  Csv peers(out + "/peers.csv",
            "Bullet peers on the same tet mesh, 60 Hz, one process; verdict: ok or why the row is invalid "
            "(steps asked for/run/substeps, NaN, sleeping, no motion, collapse or explosion, the scene's motion check); "
            "sag_m = bottom-ball drop (m); motion = the scene's motion measure: sag: bottom-ball drop (m, 1e-5..0.3), "
            "pull: free nodes' drop / driven ball's drop (0.1..0.9), bunny_drop: lowest node at the end (m, |y| < 0.05)",
            "peer,scene,iterations,particles,expected_steps,steps,substeps,median_ms,p10_ms,p90_ms,max_displacement_m,"
            "diagonal_m,rest_diagonal_m,sag_m,motion,verdict");
  Csv targets(out + "/targets_paper.csv", "", "id,measure,value,target,met");

  auto sceneRow = [&](const char* scene, int rings, int iterations, int threads, const CleaveRun& r) {
    scenes.row(fmt("%s,%d,%d,warm-quaternion,%d,%d,%d,%d,", scene, rings, iterations, threads, r.particles, r.clusters,
                   static_cast<int>(r.log.steps().size())) +
               r.log.fields() + fmt(",%.3f,%d,%d,%d,%.3f", r.initialSurfaceMs, r.fractureStep, r.groups, r.fragments,
                                       r.prepareMs));
    std::printf("%-10s %d-ring %2d it %d thr: median %.2f ms (p10 %.2f p90 %.2f max %.2f), shape matching %.2f, "
                "worst surface share %.1f %%, fracture at step %d\n",
                scene, rings, iterations, threads, r.log.total().median, r.log.total().p10, r.log.total().p90,
                r.log.total().max, r.log.medianPhase(&StepStats::shapeMatchingMs), 100 * r.log.worstSurfaceShare(),
                r.fractureStep);
    std::fflush(stdout);
  };
  const TetMesh& dumbbell = paperDumbbell();
  auto peerRow = [&](const char* scene, int iterations, const char* name, const PeerRun& r) {
    peers.row(fmt("%s,%s,%d,%d,%lld,%lld,%lld,%.4f,%.4f,%.4f,%.4g,%.4g,%.4g,%.4g,%.4g,%s", name, scene, iterations,
                  dumbbell.vertexCount(), r.check.expectedSteps, r.check.steps, r.check.substeps, r.time.median,
                  r.time.p10, r.time.p90, r.check.maxDisplacement, r.check.diagonal, r.check.restDiagonal, r.sag,
                  r.check.motion, r.check.verdict().c_str()));
    std::printf("%-16s %-9s %2d it: median %.2f ms (p10 %.2f p90 %.2f), sag %.4g m, motion %.4g, %s\n", name, scene,
                iterations, r.time.median, r.time.p10, r.time.p90, r.sag, r.check.motion, r.check.verdict().c_str());
    std::fflush(stdout);
  };

  // Validity first: a pinned dumbbell under gravity must sag by a plausible, non-zero amount.
  const PeerRun sagSoft = runPeer(makeSoftBodyPeer(dumbbell, dumbbellPeerSetup(30, false)), 0, 60, false);
  peerRow("sag", 30, "btSoftBody", sagSoft);
  const PeerRun sagFem = runPeer(makeDeformablePeer(dumbbell, dumbbellPeerSetup(30, false)), 0, 30, false);
  peerRow("sag", 30, "btDeformableBody", sagFem);
  auto sagValid = [](const PeerRun& r) { return r.check.verdict() == "ok"; };

  // The three Table-1 configurations, each followed by its peer (back to back, same process).
  SerialTaskSystem serial;
  // Each cleave run is interleaved step by step with its btSoftBody peer (same iterations).
  auto withPeer = [&](int rings, int iterations, const char* label, PeerRun& peerRun) {
    auto peer = makeSoftBodyPeer(dumbbell, dumbbellPeerSetup(iterations, true));
    std::vector<double> ms;
    const CleaveRun r = runDumbbell(rings, iterations, steps, serial, &perStep, label, [&](int k) {
      const double t = peer->step(1.0 / 60);
      if (k > 0) ms.push_back(t);
    });
    peerRun.time = summarize(ms);
    peerRun.check = peer->check();
    peerRun.check.expectedSteps = steps + 1;
    peerRun.sag = bottomSag(*peer, paperDumbbell());
    checkPull(peerRun, *peer);
    return r;
  };
  PeerRun soft30, soft30b, soft5;
  const CleaveRun r1 = withPeer(1, 30, "1ring_30it", soft30);
  sceneRow("dumbbell", 1, 30, 1, r1);
  peerRow("pull", 30, "btSoftBody", soft30);
  const CleaveRun r2 = withPeer(2, 30, "2ring_30it", soft30b);
  sceneRow("dumbbell", 2, 30, 1, r2);
  peerRow("pull", 30, "btSoftBody", soft30b);
  const CleaveRun r5 = withPeer(1, 5, "1ring_5it", soft5);
  sceneRow("dumbbell", 1, 5, 1, r5);
  peerRow("pull", 5, "btSoftBody", soft5);
  const int femSteps = std::max(20, steps / 4);  // ≈ 80 ms/step: fewer steps, still a median
  const PeerRun fem = runPeer(makeDeformablePeer(dumbbell, dumbbellPeerSetup(30, true)), 3, femSteps, true);
  peerRow("pull", 30, "btDeformableBody", fem);
  // T5: a 2-thread and a 1-thread body interleaved step by step, so both see the same machine load;
  // the cache-line round trip between the CPUs before and after, as T5 moves with it on this VM.
  const double roundTripBefore = crossCpuRoundTripNs();
  DumbbellStepper single(1, 30, serial, nullptr, "1ring_30it_1thread");
  const CleaveRun r1t2 = runDumbbell(1, 30, steps, pool, nullptr, "1ring_30it_2threads", [&](int k) { single.step(k); });
  const double roundTripAfter = crossCpuRoundTripNs();
  std::printf("cache-line round trip between the CPUs: %.0f ns before the T5 runs, %.0f ns after\n", roundTripBefore,
              roundTripAfter);
  const CleaveRun& r1again = single.run;
  sceneRow("dumbbell", 1, 30, 2, r1t2);
  sceneRow("dumbbell", 1, 30, 1, r1again);

  // Falling sphere and bunny through the plugin; the bunny's btSoftBody peer on the same mesh.
  const CleaveRun sphere = runPluginDrop(fallingSphere(), 2, 10, 1.0, steps);
  sceneRow("sphere", 2, 10, 1, sphere);
  PeerSetup bunnySetup;
  bunnySetup.totalMass = cookBody(bunny(), {}).value()->totalMass;
  bunnySetup.ground = true;
  bunnySetup.iterations = 10;
  bunnySetup.transform.translation() = Vec3(0, 0.3, 0);
  PeerRun bunnySoft;
  auto bunnyPeer = makeSoftBodyPeer(bunny(), bunnySetup);
  std::vector<double> bunnyPeerMs;
  // Interleaved with its btSoftBody peer (same mesh, same drop, 10 iterations each).
  const CleaveRun bunnyRun = runPluginDrop(bunny(), 2, 10, 0.3, steps, [&](int k) {
    const double t = bunnyPeer->step(1.0 / 60);
    if (k > 0) bunnyPeerMs.push_back(t);
  });
  sceneRow("bunny", 2, 10, 1, bunnyRun);
  bunnySoft.time = summarize(bunnyPeerMs);
  bunnySoft.check = bunnyPeer->check();
  bunnySoft.check.expectedSteps = steps + 1;
  checkDrop(bunnySoft, *bunnyPeer, bunny(), bunnySetup.transform.translation().y());
  peers.row(fmt("btSoftBody,bunny_drop,10,%d,%lld,%lld,%lld,%.4f,%.4f,%.4f,%.4g,%.4g,%.4g,0,%.4g,%s", bunny().vertexCount(),
                bunnySoft.check.expectedSteps, bunnySoft.check.steps, bunnySoft.check.substeps, bunnySoft.time.median,
                bunnySoft.time.p10, bunnySoft.time.p90, bunnySoft.check.maxDisplacement, bunnySoft.check.diagonal,
                bunnySoft.check.restDiagonal, bunnySoft.check.motion, bunnySoft.check.verdict().c_str()));
  std::printf("btSoftBody bunny 10 it: median %.2f ms, %s\n", bunnySoft.time.median, bunnySoft.check.verdict().c_str());

  // Targets. A ratio against an invalid peer row is reported but never counts as met.
  const bool softOk = soft30.check.verdict() == "ok" && soft30b.check.verdict() == "ok" && sagValid(sagSoft);
  const bool femOk = fem.check.verdict() == "ok" && sagValid(sagFem);
  const bool bunnyOk = bunnySoft.check.verdict() == "ok";
  const double t1 = r1.log.total().median / soft30.time.median;
  const double t2 = r2.log.total().median / soft30b.time.median;
  const double t3 = r1.log.total().median / fem.time.median;
  double t4 = 0;
  for (const CleaveRun* r : {&r1, &r2, &r5}) t4 = std::max(t4, r->log.worstSurfaceShare());
  const double t5 = r1again.log.total().median / r1t2.log.total().median;
  const double t8 = bunnyRun.log.total().median / bunnySoft.time.median;
  auto peerNote = [](bool ok) { return ok ? "" : " (peer row invalid)"; };
  targets.row(targetRow("T1", fmt("dumbbell 1-ring 30 it cleave / btSoftBody 30 it step%s", peerNote(softOk)).c_str(),
                        t1, "<= 1.0", softOk && t1 <= 1.0));
  targets.row(targetRow("T2", fmt("dumbbell 2-ring 30 it cleave / btSoftBody 30 it step%s", peerNote(softOk)).c_str(),
                        t2, "<= 0.5", softOk && t2 <= 0.5));
  targets.row(targetRow("T3", fmt("dumbbell 1-ring 30 it cleave / btDeformableBody (Neo-Hookean implicit) 60 Hz%s",
                                  peerNote(femOk)).c_str(),
                        t3, "<= 0.05", femOk && t3 <= 0.05));
  targets.row(targetRow("T4", "surface-generation share of the step (worst step of the three dumbbell runs)", t4,
                        "<= 0.10", t4 <= 0.10));
  targets.row(targetRow("T5",
                        fmt("dumbbell 1-ring 30 it speed-up 2 threads / 1 thread (cache-line round trip between the "
                            "CPUs: %.0f ns before and %.0f ns after)",
                            roundTripBefore, roundTripAfter).c_str(),
                        t5, ">= 1.7", t5 >= 1.7));
  targets.row(targetRow("T8", fmt("bunny 2-ring 10 it plugin world step / btSoftBody world step%s",
                                  peerNote(bunnyOk)).c_str(),
                        t8, "<= 1.0", bunnyOk && t8 <= 1.0));
  std::printf("T1 %.3g  T2 %.3g  T3 %.3g  T4 %.3g  T5 %.3g  T8 %.3g\n", t1, t2, t3, t4, t5, t8);
  return 0;
}
