// Writes the binary seeds: corpus/checkpoint/ (world files of a few particles, without their last
// 8 bytes, the checksum that checkpoint_fuzz.cpp appends) and corpus/image/ (a 48 x 48 crop of a
// sample frame as JPEG and as PNG of each depth and channel count decode() handles).
// Not part of CI; rerun when kCheckpointVersion changes:
//   build-san/fuzz/biax_fuzz_make_seeds fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <string>

#include "biax/common/atomic_file.h"
#include "biax/dem/checkpoint.h"
#include "biax/dem/integrator.h"
#include "biax/dem/shape.h"
#include "biax/dem/walls.h"
#include "biax/dem/world.h"
#include "biax/imageio/image_io.h"

#include <opencv2/imgproc.hpp>

namespace {

void write_seed(const biax::dem::World& w, const std::filesystem::path& path) {
  const std::filesystem::path tmp = path.string() + ".full";
  biax::dem::save_checkpoint(w, tmp);
  std::string data = biax::read_file(tmp);
  std::filesystem::remove(tmp);
  data.resize(data.size() - 8);
  biax::write_file_atomic(path, data);
  std::printf("%s: %zu bytes\n", path.c_str(), data.size());
}

biax::dem::World box_world(bool polygons) {
  using namespace biax::dem;
  WorldSetup s;
  s.shapes = {polygons ? make_regular_polygon(6, 0.005) : make_disk(0.005), make_disk(0.003)};
  const double xs[] = {0.006, 0.017, 0.011}, ys[] = {0.006, 0.006, 0.016};
  for (int i = 0; i < 3; ++i) {
    ParticleSpec p;
    p.shape = i % 2;
    p.size_class = p.shape == 0 ? 1 : 0;
    p.position = {xs[i], ys[i]};
    p.angle = 0.3 * i;
    s.particles.push_back(p);
  }
  for (const Wall& w : make_box_walls(0, 0, 0.024, 0.024)) s.walls.push_back(w);
  World w = make_world(s);
  step(w, 50);
  return w;
}

void write_image(const cv::Mat& image, const std::filesystem::path& path) {
  biax::imageio::EncodeOptions options;
  options.jpeg_quality = 80;
  options.png_compression = 9;
  const std::vector<unsigned char> bytes = biax::imageio::encode(image, path.extension().string(), options);
  biax::write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
  std::printf("%s: %zu bytes\n", path.c_str(), bytes.size());
}

void write_images(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const std::string frame = biax::read_file(BIAX_SOURCE_DIR "/sample_frames/disks/frame_00000.jpg");
  const cv::Mat full = biax::imageio::decode_bgr8(reinterpret_cast<const unsigned char*>(frame.data()), frame.size(), "frame");
  const cv::Mat crop = full(cv::Rect(full.cols / 2, full.rows / 2, 48, 48)).clone();
  write_image(crop, dir / "crop.jpg");
  write_image(crop, dir / "crop.png");
  cv::Mat grey, grey16, bgra;
  cv::cvtColor(crop, grey, cv::COLOR_BGR2GRAY);
  grey.convertTo(grey16, CV_16U, 257.0);
  cv::cvtColor(crop, bgra, cv::COLOR_BGR2BGRA);
  write_image(grey(cv::Rect(0, 0, 24, 24)).clone(), dir / "grey.jpg");
  write_image(grey(cv::Rect(0, 0, 24, 24)).clone(), dir / "grey.png");
  write_image(grey16(cv::Rect(0, 0, 16, 16)).clone(), dir / "grey16.png");
  write_image(bgra(cv::Rect(0, 0, 16, 16)).clone(), dir / "bgra.png");
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path root = argc > 1 ? argv[1] : "fuzz/corpus";
  write_images(root / "image");
  const std::filesystem::path dir = root / "checkpoint";
  std::filesystem::create_directories(dir);
  write_seed(biax::dem::World{}, dir / "empty_world.bin");
  write_seed(box_world(false), dir / "three_disks.bin");
  write_seed(box_world(true), dir / "hexagon_and_disks.bin");
  return 0;
}
