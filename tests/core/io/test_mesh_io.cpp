// Mesh file I/O: round trips, files made by the real tetgen and gmsh tools, and a corpus of bad files.
#include "cleave/mesh_io.h"
#include "cleave/mesh_generators.h"
#include "cleave/surface_mesh.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace fs = std::filesystem;
using namespace cleave;

namespace {

const fs::path kBadDir = fs::path(CLEAVE_TEST_DATA) / "bad";
const fs::path kMeshDir = fs::path(CLEAVE_TEST_DATA) / "meshes";

// An nx × ny × nz grid of cells, each split into 6 tets around its main diagonal (Kuhn subdivision).
TetMesh cubeGrid(int nx, int ny, int nz, double h) {
  auto id = [&](int i, int j, int k) { return (k * (ny + 1) + j) * (nx + 1) + i; };
  std::vector<Vec3> vertices;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) vertices.emplace_back(i * h, j * h * 1.1, k * h / 3.0);
  const int axisOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::vector<Tet> tets;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (const auto& order : axisOrders) {
          int c[3] = {i, j, k};
          Tet tet{};
          tet[0] = id(c[0], c[1], c[2]);
          for (int step = 0; step < 3; ++step) {
            ++c[order[step]];
            tet[step + 1] = id(c[0], c[1], c[2]);
          }
          tets.push_back(tet);
        }
  Result<TetMesh> mesh = buildTetMesh(std::move(vertices), std::move(tets), "cube grid");
  EXPECT_TRUE(mesh.ok()) << mesh.error();
  return std::move(mesh).value();
}

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("cleave_test_mesh_io_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

bool toolInstalled(const std::string& tool) {
  return std::system(("command -v " + tool + " > /dev/null 2>&1").c_str()) == 0;
}

// Runs a command in dir, output to dir/<logName>; true on exit status 0.
bool run(const TempDir& dir, const std::string& command, const std::string& logName) {
  const std::string line = "cd '" + dir.file("") + "' && " + command + " > '" + dir.file(logName) + "' 2>&1";
  return std::system(line.c_str()) == 0;
}

void expectSolidBox(const TetMesh& mesh, double volume) {
  EXPECT_GT(mesh.vertexCount(), 8);
  for (const Tet& t : mesh.tets)
    ASSERT_GT(signedTetVolume(mesh.rest[t[0]], mesh.rest[t[1]], mesh.rest[t[2]], mesh.rest[t[3]]), 0.0);
  EXPECT_NEAR(totalRestVolume(mesh), volume, 1e-9 * volume);
  EXPECT_TRUE(isClosedManifold(mesh.boundaryFaces));
}

void expectSameMesh(const TetMesh& a, const TetMesh& b) {
  ASSERT_EQ(a.vertexCount(), b.vertexCount());
  ASSERT_EQ(a.tetCount(), b.tetCount());
  for (int i = 0; i < a.vertexCount(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a.rest[i][k], b.rest[i][k]) << "vertex " << i;  // bit-identical
  EXPECT_EQ(a.tets, b.tets);
}

const char* const kCubePoly = R"(# unit cube: 8 corners, 6 facets
8 3 0 0
1 0 0 0
2 1 0 0
3 1 1 0
4 0 1 0
5 0 0 1
6 1 0 1
7 1 1 1
8 0 1 1
6 0
1
4 1 2 3 4
1
4 5 6 7 8
1
4 1 2 6 5
1
4 2 3 7 6
1
4 3 4 8 7
1
4 4 1 5 8
0
0
)";

// A 2 × 1 × 0.5 box (volume 1) built by extrusion, so no CAD kernel is needed.
const char* const kBoxGeo = R"(lc = 0.3;
Point(1) = {0, 0, 0, lc};
l[] = Extrude {2, 0, 0} { Point{1}; };
s[] = Extrude {0, 1, 0} { Line{l[1]}; };
v[] = Extrude {0, 0, 0.5} { Surface{s[1]}; };
)";

}  // namespace

TEST(MeshIo, TetGenRoundTripIsBitIdentical) {
  TempDir dir;
  const TetMesh mesh = cubeGrid(3, 2, 2, 0.1);
  Result<void> wrote = writeTetGen(mesh, dir.file("grid"));
  ASSERT_TRUE(wrote.ok()) << wrote.error();
  for (const std::string& path : {dir.file("grid"), dir.file("grid.node"), dir.file("grid.ele")}) {
    MeshReport report;
    Result<TetMesh> back = readTetGen(path, &report);
    ASSERT_TRUE(back.ok()) << back.error();
    expectSameMesh(mesh, *back);
    EXPECT_EQ(report.flippedTets, 0);
  }
  Result<TetMesh> dispatched = readTetMeshFile(dir.file("grid.ele"));
  ASSERT_TRUE(dispatched.ok()) << dispatched.error();
  expectSameMesh(mesh, *dispatched);
}

TEST(MeshIo, VtuRoundTripIsBitIdentical) {
  TempDir dir;
  const TetMesh mesh = cubeGrid(2, 2, 3, 0.7);
  std::vector<VtuPointArray> data(2);
  data[0].name = "temperature <K>";
  for (int i = 0; i < mesh.vertexCount(); ++i) data[0].values.push_back(i / 7.0);
  data[1].name = "displacement";
  data[1].components = 3;
  data[1].values.assign(3 * mesh.rest.size(), 0.25);
  Result<void> wrote = writeVtu(dir.file("grid.vtu"), mesh, data);
  ASSERT_TRUE(wrote.ok()) << wrote.error();
  Result<TetMesh> back = readVtu(dir.file("grid.vtu"));
  ASSERT_TRUE(back.ok()) << back.error();
  expectSameMesh(mesh, *back);
  Result<TetMesh> dispatched = readTetMeshFile(dir.file("grid.vtu"));
  ASSERT_TRUE(dispatched.ok()) << dispatched.error();
  expectSameMesh(mesh, *dispatched);
}

TEST(MeshIo, WritersReportInvalidInput) {
  const TetMesh mesh = cubeGrid(1, 1, 1, 1.0);
  EXPECT_FALSE(writeTetGen(mesh, "/nonexistent-dir/cube").ok());
  EXPECT_FALSE(writeVtu("/nonexistent-dir/cube.vtu", mesh).ok());
  std::vector<VtuPointArray> shortArray(1);
  shortArray[0].name = "short";
  shortArray[0].values = {1.0};
  TempDir dir;
  Result<void> wrote = writeVtu(dir.file("bad.vtu"), mesh, shortArray);
  ASSERT_FALSE(wrote.ok());
  EXPECT_NE(wrote.error().find("short"), std::string::npos) << wrote.error();
  EXPECT_FALSE(writeVtu(dir.file("bad.vtu"), mesh.rest, {Tet{0, 1, 2, 99}}).ok());
}

TEST(MeshIo, TetGenToolOutputIsASolidCube) {
  if (!toolInstalled("tetgen")) GTEST_SKIP() << "tetgen is not installed (scripts/setup installs it)";
  TempDir dir;
  writeFile(dir.file("cube.poly"), kCubePoly);
  ASSERT_TRUE(run(dir, "tetgen -pq1.4a0.01 cube.poly", "tetgen.log"));
  MeshReport report;
  Result<TetMesh> mesh = readTetGen(dir.file("cube.1"), &report);
  ASSERT_TRUE(mesh.ok()) << mesh.error();
  expectSolidBox(*mesh, 1.0);
  EXPECT_GT(mesh->tetCount(), 100);  // a0.01 bounds tet volume, so at least 100 tets
}

TEST(MeshIo, GmshToolOutputInEveryFormatIsASolidBox) {
  if (!toolInstalled("gmsh")) GTEST_SKIP() << "gmsh is not installed (scripts/setup installs it)";
  TempDir dir;
  writeFile(dir.file("box.geo"), kBoxGeo);
  const struct {
    const char* options;
    const char* output;
  } exports[] = {
      {"-format msh22", "box22.msh"},
      {"-format msh41", "box41.msh"},
      {"-format msh41 -parametric", "box41p.msh"},
      {"-format mesh", "box.mesh"},
  };
  int tetCount = -1;
  for (const auto& e : exports) {
    SCOPED_TRACE(e.output);
    ASSERT_TRUE(run(dir, std::string("gmsh -3 ") + e.options + " -o " + e.output + " box.geo", "gmsh.log"));
    Result<TetMesh> mesh = readTetMeshFile(dir.file(e.output));
    ASSERT_TRUE(mesh.ok()) << mesh.error();
    expectSolidBox(*mesh, 1.0);
    if (tetCount < 0) tetCount = mesh->tetCount();
    EXPECT_EQ(mesh->tetCount(), tetCount);  // same mesh whatever the format
  }
}

TEST(MeshIo, TetGenParsesAttributesMarkersCommentsAndOneBasedIndices) {
  const char* node = R"(# 1-based, 2 attributes, boundary markers
5 3 2 1

1 0 0 0   0.5 1e3 1
2 1 0 0   0.5 1e3 1   # trailing comment
3 0 1 0   0.5 1e3 0
4 0 0 1   0.5 1e3 0
5 1 1 1   0.5 1e3 1
)";
  const char* ele = "2 4 1\n1 1 2 3 4 7\n2 2 3 4 5 7\n# Generated by hand\n";
  MeshReport report;
  Result<TetMesh> mesh = parseTetGen(node, ele, "memory", &report);
  ASSERT_TRUE(mesh.ok()) << mesh.error();
  EXPECT_EQ(mesh->vertexCount(), 5);
  EXPECT_EQ(mesh->tetCount(), 2);
  EXPECT_EQ(mesh->tets[0], (Tet{0, 1, 2, 3}));
  EXPECT_EQ(report.flippedTets, 0);
}

TEST(MeshIo, WhollyInvertedTetFileLoadsFlipped) {
  MeshReport report;
  Result<TetMesh> mesh = readTetGen((kMeshDir / "inverted").string(), &report);
  ASSERT_TRUE(mesh.ok()) << mesh.error();
  EXPECT_EQ(report.flippedTets, 2);
  EXPECT_NEAR(totalRestVolume(*mesh), 1.0 / 6.0 + 2.0 / 6.0, 1e-15);
}

// A mix of orientations is damage (a moved vertex inverts its tets), not a convention: refused in every
// format, naming the file and the odd tet; so is a tet listed twice in any corner order.
TEST(MeshIo, MixedOrientationAndDuplicateTetsAreRefusedInEveryFormat) {
  const char* node = "5 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n4 1 1 1\n";
  Result<TetMesh> mixed = parseTetGen(node, "2 4 0\n0 0 1 2 3\n1 1 3 2 4\n", "m");
  ASSERT_FALSE(mixed.ok());
  EXPECT_NE(mixed.error().find("m.ele: 1 of 2 tets are inverted"), std::string::npos) << mixed.error();
  EXPECT_NE(mixed.error().find("first: tet 1"), std::string::npos) << mixed.error();
  // Two inverted, one positive: the one on the smaller side is named.
  Result<TetMesh> three = parseTetGen("6 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n4 1 1 1\n5 -1 0 0\n",
                                      "3 4 0\n0 1 3 2 4\n1 0 2 1 3\n2 0 5 3 2\n", "t");
  ASSERT_FALSE(three.ok());
  EXPECT_NE(three.error().find("1 of 3 tets are positive"), std::string::npos) << three.error();
  for (const char* copy : {"0 2 1 3", "3 2 1 0", "1 0 3 2", "0 1 2 3"}) {
    SCOPED_TRACE(copy);
    Result<TetMesh> twice = parseTetGen(node, std::string("3 4 0\n0 0 1 2 3\n1 1 2 3 4\n2 ") + copy + "\n", "d");
    ASSERT_FALSE(twice.ok());
    EXPECT_NE(twice.error().find("d.ele: tets 0 and 2"), std::string::npos) << twice.error();
    EXPECT_NE(twice.error().find("listed twice"), std::string::npos) << twice.error();
  }
  const char* medit = "MeshVersionFormatted 2\nDimension 3\nVertices\n5\n0 0 0 1\n1 0 0 1\n0 1 0 1\n0 0 1 1\n1 1 1 1\n"
                      "Tetrahedra\n2\n1 2 3 4 1\n2 4 3 5 1\nEnd\n";
  Result<TetMesh> m = parseMedit(medit, "x.mesh");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().find("x.mesh: 1 of 2 tets are inverted"), std::string::npos) << m.error();
}

// Whatever goes wrong with the file itself is said with its name, before anything is parsed.
TEST(MeshIo, FileProblemsNameTheFile) {
  TempDir dir;
  // A directory named like a mesh.
  fs::create_directories(dir.file("d.msh"));
  Result<TetMesh> d = readTetMeshFile(dir.file("d.msh"));
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().find("d.msh: is a directory"), std::string::npos) << d.error();
  Result<TriangleSurface> dobj = readObj(dir.file("d.msh"));
  ASSERT_FALSE(dobj.ok());
  EXPECT_NE(dobj.error().find("is a directory"), std::string::npos) << dobj.error();
  // Too large: refused from its size alone (sparse files, nothing is read): a 1 GB file, and one byte past
  // the limit.
  for (const std::uintmax_t size : {std::uintmax_t(1'000'000'000), (std::uintmax_t(1) << 28) + 1}) {
    {
      std::ofstream(dir.file("big.msh")) << "$MeshFormat\n";
    }
    fs::resize_file(dir.file("big.msh"), size);
    Result<TetMesh> big = readTetMeshFile(dir.file("big.msh"));
    ASSERT_FALSE(big.ok());
    EXPECT_NE(big.error().find("big.msh: " + std::to_string(size) + " bytes, more than the 268435456-byte (256 MiB)"),
              std::string::npos) << big.error();
  }
  // Cut inside its last number: OBJ too.
  {
    std::ofstream(dir.file("cut.obj")) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2";
  }
  Result<TriangleSurface> cut = readObj(dir.file("cut.obj"));
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.error().find("cut.obj:6: the file ends inside the number '2'"), std::string::npos) << cut.error();
}

// Extensions in any case, with one function for every reader: M.NODE reads M.NODE and M.ELE.
TEST(MeshIo, ExtensionsAreCaseInsensitive) {
  EXPECT_EQ(meshFileExtension("a/B.NoDe"), ".node");
  EXPECT_EQ(meshFileExtension("S.OBJ"), ".obj");
  EXPECT_EQ(meshFileExtension("noext"), "");
  TempDir dir;
  Result<TetMesh> box = makeBox(Vec3(1, 1, 1), 0.5);
  ASSERT_TRUE(box.ok());
  ASSERT_TRUE(writeTetGen(*box, dir.file("M")).ok());
  fs::rename(dir.file("M.node"), dir.file("M.NODE"));
  fs::rename(dir.file("M.ele"), dir.file("M.ELE"));
  for (const char* name : {"M.NODE", "M.ELE"}) {
    SCOPED_TRACE(name);
    Result<TetMesh> mesh = readTetMeshFile(dir.file(name));
    ASSERT_TRUE(mesh.ok()) << mesh.error();
    EXPECT_EQ(mesh->tetCount(), box->tetCount());
  }
  // Messages name the files as given, in their case.
  {
    std::ofstream(dir.file("M.NODE"), std::ios::app) << "garbage\n";
  }
  Result<TetMesh> bad = readTetMeshFile(dir.file("M.ELE"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("M.NODE:"), std::string::npos) << bad.error();
  ASSERT_TRUE(writeVtu(dir.file("V.VTU"), *box).ok());
  Result<TetMesh> vtu = readTetMeshFile(dir.file("V.VTU"));
  ASSERT_TRUE(vtu.ok()) << vtu.error();
  EXPECT_EQ(vtu->tetCount(), box->tetCount());
}

TEST(MeshIo, Gmsh22MapsSparseTagsAndIgnoresOtherElements) {
  Result<TetMesh> file = readGmsh((kMeshDir / "two_tets_22.msh").string());
  ASSERT_TRUE(file.ok()) << file.error();
  EXPECT_EQ(file->tetCount(), 2);
  const char* text = R"($MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
1
3 1 "solid"
$EndPhysicalNames
$Nodes
6
7 0 0 0
3 1 0 0
900 0 1 0
12 0 0 1
5 1 1 1
6 5 5 5
$EndNodes
$Elements
4
1 15 2 0 1 6
2 1 2 0 1 7 3
3 2 2 0 1 7 3 900
4 4 2 1 1 7 3 900 12
$EndElements
$NodeData
1
"unused"
$EndNodeData
)";
  MeshReport report;
  Result<TetMesh> mesh = parseGmsh(text, "memory.msh", &report);
  ASSERT_TRUE(mesh.ok()) << mesh.error();
  EXPECT_EQ(mesh->tetCount(), 1);
  EXPECT_EQ(mesh->vertexCount(), 4);
  EXPECT_EQ(report.droppedVertices, 2);  // nodes 5 and 6 belong to no tet
  EXPECT_EQ(mesh->rest[2], Vec3(0, 1, 0));
}

TEST(MeshIo, Gmsh41ReadsEntityBlocksAndParametricNodes) {
  const char* text = R"($MeshFormat
4.1 0 8
$EndMeshFormat
$Entities
1 0 0 1
1 0 0 0 0
1 0 0 0 1 1 1 0 0
$EndEntities
$Nodes
3 5 2 60
0 1 0 1
2
0 0 0
1 1 1 2
10
60
1 0 0 0.5
0 1 0 0.25
3 1 0 2
4
5
0 0 1
1 1 1
$EndNodes
$Elements
2 3 1 3
0 1 15 1
1 2
3 1 4 2
2 2 10 60 4
3 10 60 4 5
$EndElements
)";
  Result<TetMesh> mesh = parseGmsh(text, "memory41.msh");
  ASSERT_TRUE(mesh.ok()) << mesh.error();
  EXPECT_EQ(mesh->tetCount(), 2);
  EXPECT_EQ(mesh->vertexCount(), 5);
}

// A 4.1 section whose blocks hold more or fewer items than its header declares is refused by name.
TEST(MeshIo, Gmsh41BlockCountsMustMatchTheHeader) {
  const std::string nodes = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 COUNT 1 4\n3 1 0 4\n1\n2\n3\n4\n"
                            "0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n";
  auto withCount = [&](const std::string& text, const std::string& count) {
    std::string t = text;
    t.replace(t.find("COUNT"), 5, count);
    return t;
  };
  Result<TetMesh> more = parseGmsh(withCount(nodes, "3"), "more.msh");
  ASSERT_FALSE(more.ok());
  EXPECT_NE(more.error().find("node blocks hold more than the declared 3 nodes"), std::string::npos) << more.error();
  Result<TetMesh> fewer = parseGmsh(withCount(nodes, "5"), "fewer.msh");
  ASSERT_FALSE(fewer.ok());
  EXPECT_NE(fewer.error().find("node blocks hold 4 nodes, the header declares 5"), std::string::npos) << fewer.error();
  const std::string elements =
      withCount(nodes, "4") + "$Elements\n1 COUNT 1 1\n3 1 4 1\n1 1 2 3 4\n$EndElements\n";
  Result<TetMesh> moreTets = parseGmsh(withCount(elements, "0"), "more_tets.msh");
  ASSERT_FALSE(moreTets.ok());
  EXPECT_NE(moreTets.error().find("element blocks hold more than the declared 0 elements"), std::string::npos)
      << moreTets.error();
  Result<TetMesh> fewerTets = parseGmsh(withCount(elements, "2"), "fewer_tets.msh");
  ASSERT_FALSE(fewerTets.ok());
  EXPECT_NE(fewerTets.error().find("element blocks hold 1 elements, the header declares 2"), std::string::npos)
      << fewerTets.error();
  Result<TetMesh> fine = parseGmsh(withCount(elements, "1"), "fine.msh");
  ASSERT_TRUE(fine.ok()) << fine.error();
  EXPECT_EQ(fine->tetCount(), 1);
}

TEST(MeshIo, MeditKeywordsAreCaseInsensitiveAndOtherSectionsSkipped) {
  const char* text = R"(# hand written
meshversionformatted 1
DIMENSION
3
vertices 5
0 0 0 0  1 0 0 0  0 1 0 0  0 0 1 0
1 1 1 0
Edges 1
1 2 0
TRIANGLES 2
1 2 3 1
2 3 4 1
Corners 1 1
TetraHedra 2
1 2 3 4 0
2 3 4 5 0
end
anything after End is ignored
)";
  Result<TetMesh> mesh = parseMedit(text, "memory.mesh");
  ASSERT_TRUE(mesh.ok()) << mesh.error();
  EXPECT_EQ(mesh->tetCount(), 2);
  ASSERT_TRUE(readMedit((kMeshDir / "two_tets.mesh").string()).ok());
}

TEST(MeshIo, NumbersAreValidatedBeforeConversion) {
  auto withCoordinate = [](const std::string& x) {
    return "MeshVersionFormatted 2\nDimension 3\nVertices 4\n" + x +
           " 0 0 0\n1 0 0 0\n0 1 0 0\n0 0 1 0\nTetrahedra 1\n1 2 3 4 0\nEnd\n";
  };
  for (const char* good : {"+0.5", "-.5", "5.", "1e-400", "0e999", "-0", "2.5E-1", "3e0"})
    EXPECT_TRUE(parseMedit(withCoordinate(good), "m").ok()) << good;
  for (const char* bad : {"nan", "-inf", "infinity", "1e999", "1e308", "0x10", "1e", ".", "-", "1.2.3", "1,5", "1e+"})
    EXPECT_FALSE(parseMedit(withCoordinate(bad), "m").ok()) << bad;
  Result<TetMesh> far = parseMedit(withCoordinate("2e15"), "m");
  ASSERT_FALSE(far.ok());
  EXPECT_NE(far.error().find("m:4: x coordinate"), std::string::npos) << far.error();
  Result<TetMesh> tiny = parseMedit(withCoordinate("1e-400"), "m");
  ASSERT_TRUE(tiny.ok());
  EXPECT_EQ(tiny->rest[0].x(), 0.0);
}

TEST(MeshIo, WindowsLineEndingsAreAccepted) {
  std::ifstream in(kMeshDir / "two_tets_22.msh", std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  Result<TetMesh> mesh = parseGmsh(crlf, "crlf.msh");
  ASSERT_TRUE(mesh.ok()) << mesh.error();
  EXPECT_EQ(mesh->tetCount(), 2);
}

TEST(MeshIo, UnknownExtensionIsAnError) {
  Result<TetMesh> mesh = readTetMeshFile("model.stl");
  ASSERT_FALSE(mesh.ok());
  EXPECT_NE(mesh.error().find("model.stl"), std::string::npos) << mesh.error();
}

// Each bad file: the file to read, the file the error must name, a fragment of the problem, and whether the
// problem has a line (errors found after parsing, by mesh validation, have none).
struct BadFile {
  const char* read;
  const char* named;
  const char* problem;
  bool hasLine;
};

const BadFile kBadFiles[] = {
    {"tetgen_truncated_node.node", "tetgen_truncated_node.node", "unexpected end of file", true},
    {"tetgen_truncated_ele.node", "tetgen_truncated_ele.ele", "unexpected end of file", true},
    {"tetgen_out_of_range.node", "tetgen_out_of_range.ele", "node index 9 is outside 0..4", true},
    {"tetgen_negative_count.node", "tetgen_negative_count.node", "negative node count", true},
    {"tetgen_count_over_limit.node", "tetgen_count_over_limit.node", "exceeds the limit", true},
    {"tetgen_count_exceeds_file.node", "tetgen_count_exceeds_file.node", "cannot fit", true},
    {"tetgen_nan.node", "tetgen_nan.node", "got 'nan'", true},
    {"tetgen_inf.node", "tetgen_inf.node", "got 'inf'", true},
    {"tetgen_overflow.node", "tetgen_overflow.node", "overflows a double", true},
    {"tetgen_garbage.node", "tetgen_garbage.node", "got '1.5abc'", true},
    {"tetgen_extra_column.node", "tetgen_extra_column.node", "unexpected '7' after node 1", true},
    {"tetgen_second_order.node", "tetgen_second_order.ele", "second-order tets are not supported", true},
    {"tetgen_repeated_index.node", "tetgen_repeated_index.ele", "uses a node twice", true},
    {"tetgen_degenerate.node", "tetgen_degenerate.ele", "degenerate", false},
    {"coincident_corners.node", "coincident_corners.ele", "degenerate", false},
    {"tetgen_zero_tets.node", "tetgen_zero_tets.ele", "declares no tets", true},
    {"tetgen_wrong_dimension.node", "tetgen_wrong_dimension.node", "wrong dimension 2", true},
    {"tetgen_empty.node", "tetgen_empty.node", "unexpected end of file, expected node count", true},
    {"tetgen_bad_first_index.node", "tetgen_bad_first_index.node", "first node index 5", true},
    {"tetgen_trailing_content.ele", "tetgen_trailing_content.ele", "after the last tet", true},
    {"tetgen_missing_ele.node", "tetgen_missing_ele.ele", "cannot open file", false},
    {"gmsh_binary.msh", "gmsh_binary.msh", "binary .msh files are not supported", true},
    {"gmsh_version3.msh", "gmsh_version3.msh", "unsupported .msh version '3.0'", true},
    {"gmsh_missing_endnodes.msh", "gmsh_missing_endnodes.msh", "expected $EndNodes", true},
    {"gmsh_duplicate_tag.msh", "gmsh_duplicate_tag.msh", "duplicate node tag 20", true},
    {"gmsh_unknown_node.msh", "gmsh_unknown_node.msh", "unknown node tag 99", true},
    {"gmsh_overflow.msh", "gmsh_overflow.msh", "overflows a double", true},
    {"gmsh_missing_elements.msh", "gmsh_missing_elements.msh", "missing $Elements", true},
    {"gmsh_no_tets.msh", "gmsh_no_tets.msh", "no 4-node tetrahedra", true},
    {"gmsh_missing_format.msh", "gmsh_missing_format.msh", "missing $MeshFormat", true},
    {"gmsh_truncated.msh", "gmsh_truncated.msh", "unexpected end of file", true},
    {"gmsh_second_order.msh", "gmsh_second_order.msh", "second-order tets are not supported", true},
    {"gmsh_negative_count.msh", "gmsh_negative_count.msh", "negative node count", true},
    {"gmsh_empty.msh", "gmsh_empty.msh", "expected $MeshFormat", true},
    {"gmsh41_block_overflow.msh", "gmsh41_block_overflow.msh", "more than the declared 3 nodes", true},
    {"gmsh41_parametric_short.msh", "gmsh41_parametric_short.msh", "unexpected", true},
    {"medit_wrong_dimension.mesh", "medit_wrong_dimension.mesh", "wrong dimension 2", true},
    {"medit_missing_end.mesh", "medit_missing_end.mesh", "missing End", true},
    {"medit_out_of_range.mesh", "medit_out_of_range.mesh", "vertex index 0 is outside 1..5", true},
    {"medit_unknown_keyword.mesh", "medit_unknown_keyword.mesh", "unknown keyword 'Tetrahedrons'", true},
    {"medit_count_exceeds_file.mesh", "medit_count_exceeds_file.mesh", "cannot fit", true},
    {"medit_nan.mesh", "medit_nan.mesh", "got 'NaN'", true},
    {"medit_missing_vertices.mesh", "medit_missing_vertices.mesh", "Tetrahedra before Vertices", true},
    {"medit_truncated.mesh", "medit_truncated.mesh", "expected vertex count", true},
    {"vtu_hexahedron.vtu", "vtu_hexahedron.vtu", "only tetra", true},
    {"vtu_binary.vtu", "vtu_binary.vtu", "format=\"ascii\"", true},
    {"vtu_count_exceeds_file.vtu", "vtu_count_exceeds_file.vtu", "cannot fit", true},
    {"unknown_extension.obj", "unknown_extension.obj", "unknown mesh file extension", false},
    {"tetgen_duplicate_tet.node", "tetgen_duplicate_tet.ele", "tets 0 and 2 (from 0, in file order) have the same four nodes", false},
    {"tetgen_mixed_orientation.node", "tetgen_mixed_orientation.ele", "1 of 2 tets are inverted", false},
    {"tetgen_cut_short.node", "tetgen_cut_short.node", "ends inside the number '1'", true},
    {"tetgen_beyond_body_bounds.node", "tetgen_beyond_body_bounds.node", "exceeds the coordinate limit of 1e12", true},
    {"gmsh_duplicate_tet.msh", "gmsh_duplicate_tet.msh", "tets 1 and 2 (from 0, in file order)", false},
    {"medit_mixed_orientation.mesh", "medit_mixed_orientation.mesh", "1 of 2 tets are inverted", false},
    {"vtu_duplicate_tet.vtu", "vtu_duplicate_tet.vtu", "listed twice", false},
    {"directory_as_mesh.msh", "directory_as_mesh.msh", "is a directory", false},
};

TEST(MeshIo, EveryBadFileIsRejectedWithFileAndLine) {
  for (const BadFile& bad : kBadFiles) {
    SCOPED_TRACE(bad.read);
    Result<TetMesh> mesh = readTetMeshFile((kBadDir / bad.read).string());
    ASSERT_FALSE(mesh.ok());
    const std::string& message = mesh.error();
    EXPECT_NE(message.find(bad.named), std::string::npos) << message;
    EXPECT_NE(message.find(bad.problem), std::string::npos) << message;
    if (bad.hasLine) {
      EXPECT_TRUE(std::regex_search(message, std::regex(":[0-9]+: "))) << message;
    }
  }
}

TEST(MeshIo, BadCorpusAndTableAgree) {
  std::set<std::string> covered;
  for (const BadFile& bad : kBadFiles) covered.insert(fs::path(bad.read).stem().string());
  int files = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(kBadDir)) {
    ++files;
    EXPECT_TRUE(covered.count(entry.path().stem().string())) << entry.path() << " is not in kBadFiles";
  }
  EXPECT_GE(files, 25);
  EXPECT_EQ(std::size(kBadFiles), 56u) << "docs/testing.md says a corpus of 56 bad files";
}
