// Soak: a cleave body on the ground under repeated ball impacts, for many steps, checking that memory
// stays flat, nothing goes non-finite, and the per-step time follows the fragment count.
//
// Scene: a 1 m box (7³ = 343 particles, fracture on, surfaces off, the default coupling: the ground and
// the balls meet its particles) resting on a static ground; four balls are thrown at it in turn, one every 30 steps at 8–20 m/s. Every `--lifetime` steps
// the body is removed and a fresh one created, so the whole lifecycle (create, fracture, proxy rebuilds,
// destroy) repeats many times.
//
// Memory: the heap in use between two bodies (the old one deleted, the next not made; glibc's mallinfo2
// and the fracture arrays' mappings)
// must not grow: pass when the last quarter's is within 1 % of the first quarter's (after a warm-up of one
// body lifetime). VmRSS from /proc/self/status every 20 steps: its peak in the last quarter within 10 % of
// the first quarter's (RSS also holds freed memory the allocator keeps, so it moves with the heap's layout).
// Time: per quarter, mean CPU ms per step (process CPU time, so other jobs on a shared machine do not
// count) and mean proxy count; pass when the last quarter's CPU ms per proxy is within 1.5× of the first
// quarter's (step time grows with proxies/fragments, nothing else).
// Usage: cleave_soak [--steps N] [--lifetime N] [--leak-check]   (defaults 20000, 2500; CTest: 12000 / 250)
// --leak-check: under ASan, whose quarantine of freed blocks grows RSS by design, only the finiteness
// checks apply; LeakSanitizer reports leaks at exit.
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <malloc.h>
#include <memory>
#include <string>
#include <vector>

#include "fracture/page_array.h"
#include "plugin_test_world.h"

namespace {

using namespace cleave;
using namespace cleave::bullet;

// CPU time of the whole process in ms: wall time on a shared 2-core machine mostly measures the load.
double cpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

long rssKiB() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      long v = 0;
      in >> v;
      return v;
    }
    in.ignore(1 << 16, '\n');
  }
  return -1;
}

// Bytes the allocator has handed out and not got back (glibc's mallinfo2: the heap's in-use chunks plus
// mmapped blocks), plus the fracture arrays' own mappings (PageArray, which malloc does not see): exact,
// unlike RSS, which also holds freed memory the allocator keeps.
long heapInUseKiB() {
  const struct mallinfo2 m = mallinfo2();
  return long((m.uordblks + m.hblkhd + cleave::pageArrayMappedBytes()) / 1024);
}

bool finiteBt(const btVector3& v) {
  return finiteBits(double(v.x())) && finiteBits(double(v.y())) && finiteBits(double(v.z()));
}

struct Quarter {
  long rssPeak = 0;
  long heapBetween = 0;  // the most heap in use between two bodies (the old one gone, the next not made)
  double ms = 0;
  double proxies = 0;
  double fragments = 0;
  int steps = 0;
};

}  // namespace

int main(int argc, char** argv) {
  int steps = 20000, lifetime = 2500;
  bool leakCheck = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--leak-check")) leakCheck = true;
    if (i + 1 < argc && !std::strcmp(argv[i], "--steps")) steps = std::atoi(argv[++i]);
    else if (i + 1 < argc && !std::strcmp(argv[i], "--lifetime")) lifetime = std::atoi(argv[++i]);
  }
  if (steps < 8 || lifetime < 1) {
    std::fprintf(stderr, "usage: %s [--steps N>=8] [--lifetime N>=1]\n", argv[0]);
    return 2;
  }
  const btScalar dt = btScalar(1.0 / 60.0);
  bullet::test::TestWorld w(false, btVector3(0, -9.81f, 0));
  w.addRigid(w.own(std::make_unique<btBoxShape>(btVector3(20, 0.5f, 20))), 0, btVector3(0, -0.5f, 0));
  const auto asset = bullet::test::boxAsset(1.0, 6);
  BodySettings settings;
  settings.fracture.enabled = true;
  settings.fracture.surfaces = false;
  settings.fracture.toughness = 0.02;
  settings.fracture.deformationLimit = 0.1;
  const BulletCouplingSettings coupling;
  auto makeFresh = [&]() { return bullet::test::makeBody(asset, btVector3(0, 0.51f, 0), settings, coupling); };
  auto body = makeFresh();
  body->addToWorld(w.world.get());
  std::vector<btRigidBody*> balls;
  for (int b = 0; b < 4; ++b) balls.push_back(w.addBall(0.15f, 200.0f, btVector3(10.0f + 2.0f * float(b), 5, 10)));

  std::vector<Quarter> q(4);
  const int warmup = std::min(lifetime, steps / 8);
  int failures = 0;
  long rssStart = 0, rssEnd = 0;
  for (int k = 0; k < steps; ++k) {
    if (k > 0 && k % lifetime == 0) {  // a fresh body: the old one's memory must all come back
      body.reset();
      if (k >= warmup) {
        Quarter& quarter = q[static_cast<size_t>(std::min(3, 4 * k / steps))];
        quarter.heapBetween = std::max(quarter.heapBetween, heapInUseKiB());
      }
      body = makeFresh();
      body->addToWorld(w.world.get());
    }
    if (k % 30 == 0) {  // throw the next ball at the body from a ring around it
      btRigidBody* ball = balls[static_cast<size_t>(k / 30) % balls.size()];
      const double a = 2.399963 * (k / 30);  // golden angle: a different side each time
      const btVector3 from(btScalar(2.5 * std::cos(a)), 1.2f, btScalar(2.5 * std::sin(a)));
      btTransform t = btTransform::getIdentity();
      t.setOrigin(from);
      ball->setWorldTransform(t);
      ball->setLinearVelocity((btVector3(0, 0.5f, 0) - from).normalized() * btScalar(8 + (k / 30) % 13));
      ball->setAngularVelocity(btVector3(0, 0, 0));
      ball->activate(true);
    }
    const double t0 = cpuMs();
    w.world->stepSimulation(dt, 0);
    const double ms = cpuMs() - t0;
    body->clearFractureEvents();

    bool finite = !body->body().isFrozen();
    for (const Vec3& x : body->positions()) finite = finite && isFinite(x);
    for (const Vec3& v : body->body().velocities()) finite = finite && isFinite(v);
    for (const btRigidBody* b : balls) finite = finite && finiteBt(b->getWorldTransform().getOrigin());
    if (!finite) {
      std::fprintf(stderr, "step %d: non-finite state or frozen body\n", k);
      if (++failures > 5) break;
    }
    Quarter& quarter = q[static_cast<size_t>(std::min(3, 4 * k / steps))];
    if (k >= warmup || 4 * k / steps > 0) {
      ++quarter.steps;
      quarter.ms += ms;
      quarter.proxies += body->proxyCount();
      quarter.fragments += body->particleGroupCount();
      if (k % 20 == 0 || k == steps - 1) {
        const long rss = rssKiB();
        quarter.rssPeak = std::max(quarter.rssPeak, rss);
        if (rssStart == 0) rssStart = rss;
        rssEnd = rss;
      }
    }
  }

  std::printf("quarter steps  peakRSS_KiB  heap_between_KiB  cpu_ms/step  proxies  fragments\n");
  for (size_t i = 0; i < q.size(); ++i) {
    Quarter& s = q[i];
    const double n = std::max(1, s.steps);
    std::printf("%7zu %6d %12ld %17ld %12.3f %8.1f %10.1f\n", i + 1, s.steps, s.rssPeak, s.heapBetween, s.ms / n, s.proxies / n,
                s.fragments / n);
  }
  std::printf("RSS after warm-up %ld KiB, at the end %ld KiB\n", rssStart, rssEnd);
  const double rssGrowth = double(q[3].rssPeak - q[0].rssPeak) / double(q[0].rssPeak);
  const double perProxy0 = q[0].ms / std::max(1.0, q[0].proxies), perProxy3 = q[3].ms / std::max(1.0, q[3].proxies);
  const double timeRatio = perProxy3 / perProxy0;
  const double heapGrowth = double(q[3].heapBetween - q[0].heapBetween) / double(std::max(1L, q[0].heapBetween));
  std::printf("heap in use between bodies last/first quarter %+.2f %% (bound 1 %%)\n", 100 * heapGrowth);
  std::printf("peak RSS last/first quarter %+.2f %% (bound 10 %%); CPU ms per proxy-step last/first %.2f (bound 1.5)\n",
              100 * rssGrowth, timeRatio);
  if (leakCheck) std::printf("leak-check mode: memory and time bounds not applied\n");
  if (heapGrowth > 0.01 && !leakCheck) {
    std::fprintf(stderr, "FAIL: memory kept from one body to the next grew\n");
    ++failures;
  }
  if (rssGrowth > 0.10 && !leakCheck) {
    std::fprintf(stderr, "FAIL: memory grew\n");
    ++failures;
  }
  if (timeRatio > 1.5 && !leakCheck) {
    std::fprintf(stderr, "FAIL: step time grew beyond the proxy count\n");
    ++failures;
  }
  std::printf("%s\n", failures ? "FAIL" : "PASS");
  return failures ? 1 : 0;
}
