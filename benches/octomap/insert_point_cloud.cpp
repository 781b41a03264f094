// OctoMap's insertPointCloud on the rays of two N x 3 float32 .npy files (points, origins),
// the baseline of the `user_points` bench group. The rays are passed one insertPointCloud call
// per origin (OctoMap takes one sensor origin per call), at the label grid's 0.4 m resolution,
// without a range limit. Prints the milliseconds spent in insertPointCloud and the leaf count.
// Built by the bench against Debian's liboctomap-dev: g++ -O2 this.cpp -loctomap -loctomath

#include <octomap/octomap.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

// The float32 rows of an N x 3 little-endian, C-order .npy file.
static std::vector<float> read_rows(const char* path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(std::string(path) + ": cannot open");
  char magic[8];
  in.read(magic, 8);
  if (std::memcmp(magic, "\x93NUMPY", 6) != 0) throw std::runtime_error(std::string(path) + ": not .npy");
  size_t header_len = 0;
  if (magic[6] == 1) {
    unsigned char b[2];
    in.read(reinterpret_cast<char*>(b), 2);
    header_len = b[0] | (b[1] << 8);
  } else {
    unsigned char b[4];
    in.read(reinterpret_cast<char*>(b), 4);
    header_len = b[0] | (b[1] << 8) | (b[2] << 16) | (size_t(b[3]) << 24);
  }
  std::string header(header_len, ' ');
  in.read(&header[0], header_len);
  if (header.find("'<f4'") == std::string::npos || header.find("False") == std::string::npos)
    throw std::runtime_error(std::string(path) + ": expected little-endian float32 in C order");
  std::vector<char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (data.size() % 12 != 0) throw std::runtime_error(std::string(path) + ": not N x 3 rows");
  std::vector<float> rows(data.size() / 4);
  std::memcpy(rows.data(), data.data(), data.size());
  return rows;
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s POINTS.npy ORIGINS.npy\n", argv[0]);
    return 2;
  }
  try {
    std::vector<float> p = read_rows(argv[1]), o = read_rows(argv[2]);
    if (p.size() != o.size()) throw std::runtime_error("points and origins differ in length");
    // One cloud per origin, in order of first appearance.
    std::map<std::tuple<float, float, float>, size_t> index;
    std::vector<octomap::Pointcloud> clouds;
    std::vector<octomap::point3d> origins;
    for (size_t i = 0; i < p.size(); i += 3) {
      auto key = std::make_tuple(o[i], o[i + 1], o[i + 2]);
      auto it = index.find(key);
      if (it == index.end()) {
        it = index.emplace(key, clouds.size()).first;
        clouds.emplace_back();
        origins.emplace_back(o[i], o[i + 1], o[i + 2]);
      }
      clouds[it->second].push_back(p[i], p[i + 1], p[i + 2]);
    }
    octomap::OcTree tree(0.4);
    auto start = std::chrono::steady_clock::now();
    for (size_t c = 0; c < clouds.size(); ++c) tree.insertPointCloud(clouds[c], origins[c]);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::printf("insertPointCloud %.1f ms, %zu origins, %zu leaves\n", ms, clouds.size(), tree.getNumLeafNodes());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
