// The Bullet peers, built from the same tet mesh as the cleave body: btSoftBody (position-based links
// from tets, in btSoftRigidDynamicsWorld) and btDeformableBody (implicit FEM, in
// btDeformableMultiBodyDynamicsWorld). Each step is timed the same way as a cleave step (wall clock
// around stepSimulation), and each peer can tell whether it really ran (see PeerCheck).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cleave/tet_mesh.h"
#include "cleave/types.h"

namespace cleave::bench {

// The TetGen .node / .ele text of a mesh (0-based indices), as btSoftBodyHelpers::CreateFromTetGenData reads it.
std::string tetgenNodeText(const TetMesh& mesh, const Eigen::Isometry3d& transform);
std::string tetgenEleText(const TetMesh& mesh);

struct PeerSetup {
  double totalMass = 1;                     // kg, spread by node (setTotalMass(m), not from faces)
  Vec3 gravity = Vec3(0, -9.81, 0);         // m/s²
  bool ground = false;                      // a static box whose top face is y = 0
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();  // where the rest mesh is placed
  // Per rest vertex: 0 free, +1 held still, −1 driven at drivenVelocity (kinematic, zero mass).
  std::vector<int> role;
  Vec3 drivenVelocity = Vec3::Zero();       // m/s
  int iterations = 10;                      // btSoftBody: piterations
  double youngsModulus = 1e6;               // Pa, btDeformableBody's Neo-Hookean material
  double poissonRatio = 0.3;
};

// What a run did, for the validity checks: a peer that sleeps or collapses invalidates its row.
struct PeerCheck {
  long long steps = 0;       // stepSimulation calls
  long long substeps = 0;    // internal substeps Bullet reported (must equal steps at dt = fixed step)
  bool finite = true;        // no NaN/inf position
  bool sleeping = false;     // the soft body was deactivated at the end
  double maxDisplacement = 0;  // m, largest node displacement from the start
  double diagonal = 0;       // m, bounding-box diagonal at the end
  double restDiagonal = 0;   // m, at the start
  // Set by the scene that ran the peer (bench_paper.cpp): the steps it asked for, and its motion check
  // (a measure in m and, when the motion is implausible for the scene, why).
  long long expectedSteps = -1;
  double motion = 0;
  std::string motionProblem;
  std::string verdict() const;  // "ok" or why the row is invalid
};

class Peer {
 public:
  virtual ~Peer();
  virtual const char* name() const = 0;
  // One stepSimulation(dt, 1, dt); returns its wall time (ms).
  virtual double step(double dt) = 0;
  virtual int nodeCount() const = 0;
  virtual Vec3 node(int i) const = 0;
  PeerCheck check() const;

 protected:
  virtual bool isSleeping() const = 0;
  std::vector<Vec3> start_;
  long long steps_ = 0, substeps_ = 0;
};

std::unique_ptr<Peer> makeSoftBodyPeer(const TetMesh& mesh, const PeerSetup& setup);
std::unique_ptr<Peer> makeDeformablePeer(const TetMesh& mesh, const PeerSetup& setup);

}  // namespace cleave::bench
