// Meshes out and back in: binary PLY and OBJ round trips, ASCII PLY with polygons, and bad
// files rejected with the file named.
#include <worldgen/io/mesh_io.h>

#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <worldgen/core/error.h>

namespace wg::io {
namespace {

namespace fs = std::filesystem;

TriangleMesh quad_pair() {
  TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 0.5f, 1}, {1, 0.25f, 1}};
  m.normals = {{0, 1, 0}, {0, 1, 0}, {0, 1, 0}, {0, 1, 0}};
  m.indices = {0, 2, 1, 1, 2, 3};
  return m;
}

TEST(MeshIo, PlyAndObjRoundTrip) {
  const fs::path dir = fs::temp_directory_path() / fmt::format("wg_mesh_{}", ::getpid());
  fs::create_directories(dir);
  for (const char* name : {"m.ply", "m.obj"}) {
    write_mesh(dir / name, quad_pair());
    const TriangleMesh back = read_mesh(dir / name);
    const TriangleMesh ref = quad_pair();
    ASSERT_EQ(back.positions.size(), ref.positions.size()) << name;
    ASSERT_EQ(back.indices, ref.indices) << name;
    for (size_t i = 0; i < ref.positions.size(); ++i) {
      EXPECT_EQ(back.positions[i], ref.positions[i]) << name;
      EXPECT_EQ(back.normals[i], ref.normals[i]) << name;
    }
  }
  fs::remove_all(dir);
}

// A point cloud (no faces) is refused as a mesh but read back as points, bit for bit
TEST(MeshIo, PointCloudPlyReadsBackAsPoints) {
  const fs::path f = fs::temp_directory_path() / fmt::format("wg_points_{}.ply", ::getpid());
  PointCloud pc;
  pc.positions = {1.5f, -2.25f, 1e-7f, 3.0e4f, 0.1f, -0.3f};
  pc.property_names = {"diameter"};
  pc.properties = {0.5f, 2.0f};
  write_points_ply(f, pc);
  const std::vector<Vec3f> back = read_ply_points(f);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0], Vec3f(1.5f, -2.25f, 1e-7f));
  EXPECT_EQ(back[1], Vec3f(3.0e4f, 0.1f, -0.3f));
  EXPECT_THROW(read_mesh(f), InputError);
  fs::remove(f);
  EXPECT_THROW(read_ply_points(f), InputError);
}

TEST(MeshIo, AsciiPlyPolygonsAreFanned) {
  const fs::path f = fs::temp_directory_path() / fmt::format("wg_ascii_{}.ply", ::getpid());
  std::ofstream(f) << "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0\n1 1 0\n0.5 1.5 0\n0 1 0\n5 0 1 2 3 4\n";
  const TriangleMesh m = read_mesh(f);
  EXPECT_EQ(m.positions.size(), 5u);
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 3, 4}));
  EXPECT_TRUE(m.normals.empty());
  fs::remove(f);
}

TEST(MeshIo, BadMeshesNameTheFile) {
  const fs::path f = fs::temp_directory_path() / fmt::format("wg_bad_{}.obj", ::getpid());
  std::ofstream(f) << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
  try {
    read_mesh(f);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  fs::remove(f);
  EXPECT_THROW(read_mesh("/nonexistent/m.ply"), InputError);
  EXPECT_THROW(read_mesh(fs::temp_directory_path() / "m.stl"), InputError);
}

// What the mutated inputs of issue 10 hit: every one a message naming the source and the
// line (ASCII) or element (binary), never std::stoll's exception, an allocation the file
// cannot back, or a float conversion out of range.
void expect_error(std::string_view bytes, MeshFormat f, std::string_view says) {
  try {
    parse_mesh(bytes, f, "hostile.mesh");
    ADD_FAILURE() << "no error for: " << bytes.substr(0, 80);
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.rfind("hostile.mesh: ", 0), 0u) << w;
    EXPECT_NE(w.find(says), std::string::npos) << w;
    EXPECT_LE(w.size(), 600u);
  }
}

TEST(MeshIo, HostileObjFaces) {
  const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_error(v + "f 1//- 2 3\n", MeshFormat::Obj, "line 4: bad face index '1//-'");
  expect_error(v + "f 1/2/x 2 3\n", MeshFormat::Obj, "line 4: bad face index '1/2/x'");
  expect_error(v + "f 1 2 99999999999999999999999\n", MeshFormat::Obj, "line 4: bad face index");
  expect_error(v + "f 1/1 2 3\n", MeshFormat::Obj, "texture coordinate index 1 out of range");
  expect_error(v + "f 1 2 -4\n", MeshFormat::Obj, "vertex index -4 out of range");
  expect_error(v + "f 1/2/3/4 2 3\n", MeshFormat::Obj, "bad face index");
  expect_error("v 0 0 1e39\n", MeshFormat::Obj, "line 1: coordinate 1e+39 is outside the range of a 32-bit float");
  expect_error("v 0 nan 0\n", MeshFormat::Obj, "'nan' is not a number");
  expect_error("v 0 0\n", MeshFormat::Obj, "line 1: bad vertex");
  // control characters of a token are escaped, a long one is cut
  expect_error(v + "f \x1b[2J 2 3\n", MeshFormat::Obj, "'\\x1b[2J'");
  expect_error(v + "f " + std::string(100000, '7') + "x 2 3\n", MeshFormat::Obj, "more bytes)");
  // and a good one with every corner form and negative indices still reads
  const TriangleMesh m = parse_mesh(v + "vt 0 0\nvn 0 0 1\nf 1/1/1 2//1 -1/1\n", MeshFormat::Obj, "ok.obj");
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2}));
  ASSERT_EQ(m.normals.size(), 3u);
  EXPECT_EQ(m.normals[0].z, 1.0f);
}

TEST(MeshIo, HostilePlyCountsAndValues) {
  const std::string ascii = "ply\nformat ascii 1.0\n";
  // a count the file cannot hold is refused before it is allocated
  expect_error(ascii + "element vertex 4000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n",
               MeshFormat::Ply, "element 'vertex' claims 4000000000000 records");
  expect_error(ascii + "element vertex -1\nend_header\n", MeshFormat::Ply, "line 3: element 'vertex' needs a count");
  expect_error(ascii + "element vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
                       "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n",
               MeshFormat::Ply, "a list of 200 values");
  expect_error(ascii + "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 zz\n",
               MeshFormat::Ply, "line 8: 'zz' is not a number");
  expect_error(ascii + "element vertex 1\nproperty flaot x\nend_header\n", MeshFormat::Ply, "line 4: unknown PLY property type 'flaot'");
  expect_error(ascii + "element junk 1000\nend_header\n", MeshFormat::Ply, "has 1000 records but no properties");
  expect_error(ascii + "element vertex 1\n", MeshFormat::Ply, "no end_header");
  expect_error("ply\nformat binary_big_endian 1.0\nend_header\n", MeshFormat::Ply, "'binary_big_endian' is not supported");
  // binary: a face index that is not one, a file that ends inside a record
  std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                    "element face 1\nproperty list uchar float vertex_indices\nend_header\n";
  std::string body(36, '\0');
  const unsigned char n = 3;
  const float idx[3] = {0.0f, 1.5f, 2.0f};
  std::string face(reinterpret_cast<const char*>(&n), 1);
  face.append(reinterpret_cast<const char*>(idx), sizeof idx);
  expect_error(bin + body + face, MeshFormat::Ply, "element 'face' 0: face index 1.5 is not a vertex index");
  expect_error(bin + body.substr(0, 30), MeshFormat::Ply, "element 'vertex' claims 3 records, more than the file's 30 bytes");
}
}  // namespace
}  // namespace wg::io
