// The VTK writers' base64 (RFC 4648 test vectors) and the binary arrays' layout.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <zlib.h>

#include "biax/dem/vtk.h"
#include "test_worlds.h"
#include "../temp_dir.h"

using namespace biax::dem;

TEST(Vtk, Base64MatchesRfc4648) {
  const auto b = [](const std::string& s) { return base64_encode(s.data(), s.size()); };
  EXPECT_EQ(b(""), "");
  EXPECT_EQ(b("f"), "Zg==");
  EXPECT_EQ(b("fo"), "Zm8=");
  EXPECT_EQ(b("foo"), "Zm9v");
  EXPECT_EQ(b("foob"), "Zm9vYg==");
  EXPECT_EQ(b("fooba"), "Zm9vYmE=");
  EXPECT_EQ(b("foobar"), "Zm9vYmFy");
  const unsigned char high[] = {0xff, 0xfe, 0x00};
  EXPECT_EQ(base64_encode(high, 3), "//4A");
}

TEST(Vtk, ParticleFileIsBinaryWithOnePolygonPerParticle) {
  WorldSetup s = biax::dem::testing::grid_in_box(make_regular_polygon(6, 0.005), make_disk(0.003), 4, 3, 9);
  World w = make_world(s);
  const auto path = (biax::testing::temp_path("vtk_test") += ".vtp");
  write_vtk_particles(w, path, 16, {{"eps_s", 0.125}});
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  std::filesystem::remove(path);
  EXPECT_NE(xml.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_EQ(xml.find("format=\"ascii\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfPolys=\"" + std::to_string(w.size()) + "\""), std::string::npos);
  EXPECT_NE(xml.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  // The field value: base64 of the zlib header (1 block of 2^20 bytes, the last one 8 bytes, its
  // compressed size), then base64 of the compressed double.
  const double v = 0.125;
  uLongf size = compressBound(8);
  std::vector<unsigned char> z(size);
  ASSERT_EQ(compress2(z.data(), &size, reinterpret_cast<const Bytef*>(&v), 8, 1), Z_OK);
  const std::uint64_t header[4] = {1, 1 << 20, 8, size};
  EXPECT_NE(xml.find(base64_encode(header, sizeof header) + base64_encode(z.data(), size)), std::string::npos);
}
