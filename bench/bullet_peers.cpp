#include "bullet_peers.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <unistd.h>

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletDynamics/ConstraintSolver/btSequentialImpulseConstraintSolver.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableGravityForce.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btDeformableNeoHookeanForce.h>
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>

#include "harness.h"

namespace cleave::bench {

std::string tetgenNodeText(const TetMesh& mesh, const Eigen::Isometry3d& transform) {
  std::ostringstream out;
  out.precision(9);
  out << mesh.vertexCount() << " 3 0 0\n";
  for (int i = 0; i < mesh.vertexCount(); ++i) {
    const Vec3 p = transform * mesh.rest[i];
    out << i << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  }
  return out.str();
}

std::string tetgenEleText(const TetMesh& mesh) {
  std::ostringstream out;
  out << mesh.tetCount() << " 4 0\n";
  for (int t = 0; t < mesh.tetCount(); ++t) {
    const Tet& k = mesh.tets[t];
    out << t << ' ' << k[0] << ' ' << k[1] << ' ' << k[2] << ' ' << k[3] << '\n';
  }
  return out.str();
}

std::string PeerCheck::verdict() const {
  if (steps == 0) return "invalid: never stepped";
  if (expectedSteps >= 0 && steps != expectedSteps) return fmt("invalid: %lld steps, %lld asked for", steps, expectedSteps);
  if (substeps != steps) return fmt("invalid: %lld substeps for %lld steps", substeps, steps);
  if (!finite) return "invalid: non-finite positions";
  if (sleeping) return "invalid: deactivated (sleeping)";
  if (maxDisplacement < 1e-5) return "invalid: nodes did not move";
  if (diagonal < 0.5 * restDiagonal) return fmt("invalid: collapsed (diagonal %.3g of %.3g m)", diagonal, restDiagonal);
  if (diagonal > 20 * restDiagonal) return fmt("invalid: exploded (diagonal %.3g of %.3g m)", diagonal, restDiagonal);
  if (!motionProblem.empty()) return "invalid: " + motionProblem;
  return "ok";
}

Peer::~Peer() = default;

PeerCheck Peer::check() const {
  PeerCheck c;
  c.steps = steps_;
  c.substeps = substeps_;
  c.sleeping = isSleeping();
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  Vec3 lo0 = lo, hi0 = hi;
  for (int i = 0; i < nodeCount(); ++i) {
    const Vec3 p = node(i);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      c.finite = false;
      continue;
    }
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    lo0 = lo0.cwiseMin(start_[i]);
    hi0 = hi0.cwiseMax(start_[i]);
    c.maxDisplacement = std::max(c.maxDisplacement, (p - start_[i]).norm());
  }
  c.diagonal = (hi - lo).norm();
  c.restDiagonal = (hi0 - lo0).norm();
  return c;
}

namespace {

btVector3 bt(const Vec3& v) { return btVector3(btScalar(v.x()), btScalar(v.y()), btScalar(v.z())); }

// CreateFromTetGenData prints node/link counts to stdout; keep the bench output readable.
btSoftBody* createQuietly(btSoftBodyWorldInfo& info, const TetMesh& mesh, const PeerSetup& setup) {
  const std::string node = tetgenNodeText(mesh, setup.transform), ele = tetgenEleText(mesh);
  std::fflush(stdout);
  const int saved = dup(1);
  std::FILE* devnull = std::fopen("/dev/null", "w");
  if (devnull) dup2(fileno(devnull), 1);
  // Links from tets (btetralinks), no face links, no boundary faces (no soft-soft collisions here).
  btSoftBody* body = btSoftBodyHelpers::CreateFromTetGenData(info, ele.c_str(), nullptr, node.c_str(), false, true, false);
  std::fflush(stdout);
  if (saved >= 0) {
    dup2(saved, 1);
    close(saved);
  }
  if (devnull) std::fclose(devnull);
  return body;
}

// Common tail of both peers: masses (by node, then pins), activation, driven nodes before each step.
class BulletPeerBase : public Peer {
 public:
  int nodeCount() const override { return body_->m_nodes.size(); }
  Vec3 node(int i) const override {
    const btVector3& p = body_->m_nodes[i].m_x;
    return Vec3(double(p.x()), double(p.y()), double(p.z()));
  }

 protected:
  void configureBody(const PeerSetup& setup) {
    setup_ = setup;
    // setTotalMass(m) spreads the mass over the nodes; setTotalMass(m, true) weighs by face area and
    // leaves interior nodes massless, so the body collapses.
    body_->setTotalMass(btScalar(setup.totalMass));
    for (int i = 0; i < body_->m_nodes.size(); ++i)
      if (i < static_cast<int>(setup.role.size()) && setup.role[i] != 0) body_->setMass(i, 0);
    body_->setActivationState(DISABLE_DEACTIVATION);  // else it sleeps and costs nothing
    body_->m_sleepingThreshold = 0;
    for (int i = 0; i < body_->m_nodes.size(); ++i) start_.push_back(node(i));
  }

  // Driven nodes are kinematic: zero mass, position and velocity set before every step.
  void drive(double time) {
    if (setup_.drivenVelocity.isZero()) return;
    for (int i = 0; i < body_->m_nodes.size(); ++i)
      if (i < static_cast<int>(setup_.role.size()) && setup_.role[i] < 0) {
        body_->m_nodes[i].m_x = bt(start_[i] + time * setup_.drivenVelocity);
        body_->m_nodes[i].m_v = bt(setup_.drivenVelocity);
      }
  }

  bool isSleeping() const override { return body_->getActivationState() == ISLAND_SLEEPING; }

  void addGround(btDiscreteDynamicsWorld& world) {
    groundShape_ = std::make_unique<btBoxShape>(btVector3(5, 0.5, 5));
    btRigidBody::btRigidBodyConstructionInfo info(0, nullptr, groundShape_.get());
    info.m_startWorldTransform.setOrigin(btVector3(0, -0.5, 0));
    ground_ = std::make_unique<btRigidBody>(info);
    world.addRigidBody(ground_.get());
  }

  double timedStep(btDiscreteDynamicsWorld& world, double dt) {
    drive(time_);
    const double t0 = nowMs();
    const int n = world.stepSimulation(btScalar(dt), 1, btScalar(dt));
    const double ms = nowMs() - t0;
    time_ += dt;
    ++steps_;
    substeps_ += n;
    return ms;
  }

  PeerSetup setup_;
  btSoftBody* body_ = nullptr;  // owned by the derived class (deleted after leaving its world)
  double time_ = 0;
  std::unique_ptr<btCollisionShape> groundShape_;
  std::unique_ptr<btRigidBody> ground_;
};

class SoftBodyPeer final : public BulletPeerBase {
 public:
  SoftBodyPeer(const TetMesh& mesh, const PeerSetup& setup)
      : dispatcher_(&config_), world_(&dispatcher_, &broadphase_, &solver_, &config_) {
    world_.setGravity(bt(setup.gravity));
    btSoftBodyWorldInfo& info = world_.getWorldInfo();
    info.m_gravity = bt(setup.gravity);
    info.m_dispatcher = &dispatcher_;
    info.m_broadphase = &broadphase_;
    info.m_sparsesdf.Initialize();
    if (setup.ground) addGround(world_);
    body_ = createQuietly(info, mesh, setup);
    body_->m_cfg.piterations = setup.iterations;  // = the cleave body's shape-matching iterations
    body_->m_cfg.kDF = 0.5;
    body_->m_cfg.collisions = btSoftBody::fCollision::SDF_RS;  // soft vs rigid (the ground)
    // btSoftBody's default collision margin is 0.25 m: the bunny (0.29 m tall) then rests 0.24 m above
    // the ground (the drop's motion check caught it). The cleave proxies' margin (coupling default).
    body_->getCollisionShape()->setMargin(btScalar(0.01));
    world_.addSoftBody(body_);
    configureBody(setup);
  }
  ~SoftBodyPeer() override {
    world_.removeSoftBody(body_);
    delete body_;
    if (ground_) world_.removeRigidBody(ground_.get());
  }
  const char* name() const override { return "btSoftBody"; }
  double step(double dt) override { return timedStep(world_, dt); }

 private:
  btSoftBodyRigidBodyCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btSequentialImpulseConstraintSolver solver_;
  btSoftRigidDynamicsWorld world_;
};

class DeformablePeer final : public BulletPeerBase {
 public:
  DeformablePeer(const TetMesh& mesh, const PeerSetup& setup) : dispatcher_(&config_) {
    solver_.setDeformableSolver(&deformableSolver_);
    world_ = std::make_unique<btDeformableMultiBodyDynamicsWorld>(&dispatcher_, &broadphase_, &solver_, &config_,
                                                                  &deformableSolver_);
    world_->setGravity(bt(setup.gravity));
    // Backward Euler in the solver. Not world_->setImplicit(true): in Debian's 3.24 that flag makes the
    // body stand still (measured: zero displacement under gravity, 3 ms/step instead of ~180).
    deformableSolver_.setImplicit(true);
    btSoftBodyWorldInfo& info = world_->getWorldInfo();
    info.m_gravity = bt(setup.gravity);
    info.m_sparsesdf.Initialize();
    if (setup.ground) addGround(*world_);
    body_ = createQuietly(info, mesh, setup);
    body_->m_cfg.kKHR = 1;
    body_->m_cfg.kCHR = 1;
    body_->m_cfg.kDF = 0.5;
    body_->m_cfg.collisions = btSoftBody::fCollision::SDF_RD;  // deformable vs rigid (the ground)
    world_->addSoftBody(body_);
    configureBody(setup);
    gravity_ = std::make_unique<btDeformableGravityForce>(bt(setup.gravity));
    world_->addForce(body_, gravity_.get());
    // Lamé parameters of the material. Debian's 3.24 ships btDeformableCorotatedForce without its
    // force differential (an empty addScaledElasticForceDifferential), so the implicit solve would
    // not see its stiffness; Neo-Hookean is the complete implicit FEM Bullet offers.
    const double E = setup.youngsModulus, nu = setup.poissonRatio;
    const double mu = E / (2 * (1 + nu)), lambda = E * nu / ((1 + nu) * (1 - 2 * nu));
    elastic_ = std::make_unique<btDeformableNeoHookeanForce>(btScalar(mu), btScalar(lambda), btScalar(0.01));
    world_->addForce(body_, elastic_.get());
  }
  ~DeformablePeer() override {
    world_->removeSoftBody(body_);
    delete body_;
    if (ground_) world_->removeRigidBody(ground_.get());
    world_.reset();
  }
  const char* name() const override { return "btDeformableBody"; }
  double step(double dt) override { return timedStep(*world_, dt); }

 private:
  btSoftBodyRigidBodyCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btDeformableBodySolver deformableSolver_;
  btDeformableMultiBodyConstraintSolver solver_;
  std::unique_ptr<btDeformableMultiBodyDynamicsWorld> world_;
  std::unique_ptr<btDeformableGravityForce> gravity_;
  std::unique_ptr<btDeformableNeoHookeanForce> elastic_;
};

}  // namespace

std::unique_ptr<Peer> makeSoftBodyPeer(const TetMesh& mesh, const PeerSetup& setup) {
  return std::make_unique<SoftBodyPeer>(mesh, setup);
}

std::unique_ptr<Peer> makeDeformablePeer(const TetMesh& mesh, const PeerSetup& setup) {
  return std::make_unique<DeformablePeer>(mesh, setup);
}

}  // namespace cleave::bench
