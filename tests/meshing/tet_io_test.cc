// Tet-mesh files: every format round-trips, Bullet loads the TetGen and VTK
// outputs and they hang under gravity without blowing up, bad files are named.

#include "softlab/meshing/tet_io.h"

#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableGravityForce.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btDeformableNeoHookeanForce.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "meshing/procedural.h"
#include "common/temp_folder.h"
#include "softlab/core/error.h"
#include "softlab/meshing/embedding.h"
#include "softlab/meshing/quality.h"
#include "softlab/meshing/tet_mesher.h"

namespace softlab {
namespace {

std::string Folder() {
  static const std::string folder = testing::MakeTempFolder("tet_io_test");
  return folder;
}

const TetMesh& Cylinder() {
  static const TetMesh mesh = MeshSurface(testing::Cylinder(0.01, 0.04, 24), {});
  return mesh;
}

std::string Read(const std::string& path) { return testing::ReadText(path); }

TEST(TetIoTest, EveryFormatRoundTrips) {
  const TetMesh& mesh = Cylinder();
  for (const char* name : {"m.node", "m.tet", "m.mesh", "m.vtk", "m.msh"}) {
    const std::string path = Folder() + "/" + name;
    WriteTetMesh(mesh, path);
    const TetMesh back = ReadTetMesh(path);
    EXPECT_EQ(back.V, mesh.V) << name;  // numbers are written to round-trip exactly
    EXPECT_EQ(back.T, mesh.T) << name;
  }
  // Output units: millimetres written, millimetres read back.
  const std::string path = Folder() + "/mm.vtk";
  WriteTetMesh(mesh, path, TetFormat::kAuto, {1e-3, nullptr});
  EXPECT_TRUE(ReadTetMesh(path, TetFormat::kAuto, 1e-3).V.isApprox(mesh.V, 1e-15));
}

TEST(TetIoTest, WrittenMeshesArePositiveWithoutUnusedVertices) {
  const TetMesh& mesh = Cylinder();
  EXPECT_EQ(MeasureQuality(mesh, 0.0).inverted_tets, 0);
  std::vector<int> used(mesh.V.rows(), 0);
  for (int t = 0; t < mesh.T.rows(); ++t)
    for (int c = 0; c < 4; ++c) used[mesh.T(t, c)] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0);
  // The boundary is a closed surface enclosing the mesh's volume.
  SurfaceMesh boundary{mesh.V, BoundaryFaces(mesh.T)};
  EXPECT_NEAR(EnclosedVolume(boundary), MeasureQuality(mesh, 0).mesh_volume_m3, 1e-15);
}

TEST(TetIoTest, TetEmbedsRenderVerticesBarycentrically) {
  const SurfaceMesh surface = testing::Cylinder(0.01, 0.04, 24);
  const TetMesh& mesh = Cylinder();
  const TetCoordinates embedding = LocateInTets(mesh, surface.V);
  for (int p = 0; p < surface.V.rows(); ++p) {
    ASSERT_GE(embedding.tet(p), 0);
    EXPECT_NEAR(embedding.weights.row(p).sum(), 1.0, 1e-12);
    Eigen::RowVector3d rebuilt = Eigen::RowVector3d::Zero();
    for (int c = 0; c < 4; ++c) rebuilt += embedding.weights(p, c) * mesh.V.row(mesh.T(embedding.tet(p), c));
    EXPECT_LT((rebuilt - surface.V.row(p)).norm(), 1e-9) << "point " << p;
    EXPECT_GT(embedding.weights.row(p).minCoeff(), -0.1) << "point " << p;  // inside or just outside
  }
  const std::string path = Folder() + "/embedded.tet";
  WriteTetMesh(mesh, path, TetFormat::kTet, {1.0, &surface});
  const std::string text = Read(path);
  EXPECT_EQ(static_cast<long>(std::count(text.begin(), text.end(), 'l')) >= surface.V.rows(), true);
  EXPECT_EQ(ReadTetMesh(path).T, mesh.T);
}

// Bullet's solver with its conjugate-gradient iterations capped (they are
// protected): the default tolerance is never met in double precision.
class CappedSolver : public btDeformableBodySolver {
 public:
  CappedSolver() { m_cg.m_maxIterations = 50; }
};

// Hangs a Bullet soft body by its top nodes for one second; returns the lowest z.
double HangInBullet(btSoftBody* body, btDeformableMultiBodyDynamicsWorld* world) {
  double top = -1e30;
  for (int n = 0; n < body->m_nodes.size(); ++n) top = std::max<double>(top, body->m_nodes[n].m_x.z());
  for (int n = 0; n < body->m_nodes.size(); ++n) {
    body->setMass(n, body->m_nodes[n].m_x.z() > top - 1e-4 ? 0.0 : 1e-3);
  }
  body->m_sleepingThreshold = 0;
  world->addSoftBody(body);
  btDeformableGravityForce gravity(btVector3(0, 0, -9.81));
  btDeformableNeoHookeanForce elastic(4e5, 4e6, 0.02);
  world->addForce(body, &gravity);
  world->addForce(body, &elastic);
  world->setImplicit(true);
  world->setUseProjection(true);
  for (int s = 0; s < 100; ++s) world->stepSimulation(0.01, 0);
  double low = 1e30;
  for (int n = 0; n < body->m_nodes.size(); ++n) {
    const btVector3& x = body->m_nodes[n].m_x;
    EXPECT_TRUE(std::isfinite(x.x()) && std::isfinite(x.y()) && std::isfinite(x.z()));
    low = std::min<double>(low, x.z());
  }
  world->removeSoftBodyForce(body);
  world->removeSoftBody(body);
  return low;
}

TEST(TetIoTest, BulletLoadsTetgenAndVtkAndTheyHang) {
  MeshingOptions coarse;
  coarse.size_m = 0.005;
  const TetMesh mesh = MeshSurface(testing::Cylinder(0.01, 0.04, 24), coarse);
  WriteTetMesh(mesh, Folder() + "/bullet.node");
  WriteTetMesh(mesh, Folder() + "/bullet.vtk");
  const double bottom = mesh.V.col(2).minCoeff();
  for (const bool vtk : {false, true}) {
    btSoftBodyRigidBodyCollisionConfiguration config;
    btCollisionDispatcher dispatcher(&config);
    btDbvtBroadphase broadphase;
    CappedSolver solver;
    btDeformableMultiBodyConstraintSolver constraint_solver;
    constraint_solver.setDeformableSolver(&solver);
    btDeformableMultiBodyDynamicsWorld world(&dispatcher, &broadphase, &constraint_solver, &config, &solver);
    world.setGravity(btVector3(0, 0, -9.81));
    btSoftBody* body = nullptr;
    if (vtk) {
      body = btSoftBodyHelpers::CreateFromVtkFile(world.getWorldInfo(), (Folder() + "/bullet.vtk").c_str());
    } else {
      const std::string ele = Read(Folder() + "/bullet.ele"), node = Read(Folder() + "/bullet.node");
      body = btSoftBodyHelpers::CreateFromTetGenData(world.getWorldInfo(), ele.c_str(), nullptr, node.c_str(),
                                                     false, true, true);
    }
    ASSERT_NE(body, nullptr);
    ASSERT_EQ(body->m_nodes.size(), mesh.V.rows());
    ASSERT_EQ(body->m_tetras.size(), mesh.T.rows());
    const double low = HangInBullet(body, &world);
    // It sags a little under its own weight and does not fly apart (4 cm long).
    EXPECT_LT(low, bottom + 1e-9) << (vtk ? "vtk" : "tetgen");
    EXPECT_GT(low, bottom - 0.04) << (vtk ? "vtk" : "tetgen");
    delete body;
  }
}

std::string ErrorOf(const std::string& name, const std::string& content) {
  const std::string path = Folder() + "/" + name;
  std::ofstream(path) << content;
  try {
    ReadTetMesh(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(TetIoTest, BadFilesAreNamedWithTheirLine) {
  const std::string f = Folder();
  EXPECT_EQ(ErrorOf("range.tet", "v 0 0 0\nv 1 0 0\nv 0 1 0\nt 0 1 2 3\n"),
            f + "/range.tet:4: tet refers to vertex 3 but there are 3");
  EXPECT_EQ(ErrorOf("word.tet", "v 0 0 0\nq 1\n"), f + "/word.tet:2: unknown line 'q' (expected v, t or l)");
  EXPECT_EQ(ErrorOf("x.vtk", "POINTS 99999999 double\n0 0 0\n"),
            f + "/x.vtk:1: point count 99999999 does not fit a file of 29 bytes");
  EXPECT_EQ(ErrorOf("cut.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n"),
            f + "/cut.msh:6: file ends inside $Nodes");
  EXPECT_EQ(ErrorOf("bin.msh", "$MeshFormat\n2.2 1 8\n"), f + "/bin.msh:2: binary Gmsh files are not supported");
  EXPECT_NE(ErrorOf("none.mesh", "MeshVersionFormatted 1\nDimension 3\nEnd\n").find("no tetrahedra"),
            std::string::npos);
  std::ofstream(f + "/half.node") << "2 3 0 0\n0 0 0 0\n1 1 0 0\n";
  EXPECT_EQ(ErrorOf("half.ele", "1 4 0\n0 0 1 2 3\n"), f + "/half.ele:2: tet refers to vertex 2 but there are 2");
}

}  // namespace
}  // namespace softlab
