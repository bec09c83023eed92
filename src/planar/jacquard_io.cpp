#include "graspldm_ros/planar/jacquard_io.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <locale>
#include <sstream>
#include <tuple>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace graspldm_ros::planar {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kDepthSuffix = "_perfect_depth.tiff";

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// The whole field as a finite number (the C locale: '.' decimals).
bool parseNumber(const std::string& field, double& out) {
  const std::string t = trim(field);
  if (t.empty()) return false;
  std::istringstream in(t);
  in.imbue(std::locale::classic());
  in >> out;
  return in && in.peek() == std::char_traits<char>::eof() && std::isfinite(out);
}

// The number k in front of "<k>_<object_id>"; -1 when there is none.
long sceneNumber(const std::string& prefix) {
  const auto us = prefix.find('_');
  const std::string head = prefix.substr(0, us);
  if (head.empty() || head.size() > 9 ||
      !std::all_of(head.begin(), head.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stol(head);
}

}  // namespace

std::vector<JacquardScene> scanJacquard(const fs::path& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec))
    throw JacquardError("Jacquard root " + root.string() + ": not a folder");
  std::vector<JacquardScene> scenes;
  for (fs::recursive_directory_iterator it(root, fs::directory_options::skip_permission_denied, ec),
       end;
       it != end; it.increment(ec)) {
    if (ec) throw JacquardError("Jacquard root " + root.string() + ": " + ec.message());
    if (!it->is_regular_file(ec)) continue;
    const std::string name = it->path().filename().string();
    if (name.size() <= kDepthSuffix.size() ||
        name.compare(name.size() - kDepthSuffix.size(), kDepthSuffix.size(), kDepthSuffix) != 0)
      continue;
    JacquardScene scene;
    scene.directory = it->path().parent_path();
    scene.prefix = name.substr(0, name.size() - kDepthSuffix.size());
    scene.object_id = scene.directory.filename().string();
    if (!fs::is_regular_file(scene.graspsPath(), ec)) continue;
    scene.has_mask = fs::is_regular_file(scene.maskPath(), ec);
    scenes.push_back(std::move(scene));
  }
  std::sort(scenes.begin(), scenes.end(), [](const JacquardScene& a, const JacquardScene& b) {
    return std::make_tuple(a.directory.string(), sceneNumber(a.prefix), a.prefix) <
           std::make_tuple(b.directory.string(), sceneNumber(b.prefix), b.prefix);
  });
  return scenes;
}

std::vector<PlanarGrasp> parseJacquardGrasps(const std::string& text, const std::string& name) {
  std::vector<PlanarGrasp> grasps;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (trim(line).empty()) continue;
    auto fail = [&](const std::string& why) {
      throw JacquardError(name + ":" + std::to_string(number) + ": " + why + " in '" + trim(line) +
                          "'");
    };
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ';')) fields.push_back(field);
    if (!line.empty() && line.back() == ';') fields.push_back("");
    if (fields.size() != 5)
      fail("expected 5 fields x;y;theta;w;h, got " + std::to_string(fields.size()));
    double v[5];
    const char* names[5] = {"x", "y", "theta", "w", "h"};
    for (int i = 0; i < 5; ++i) {
      if (!parseNumber(fields[i], v[i]))
        fail(std::string(names[i]) + " is not a finite number ('" + trim(fields[i]) + "')");
    }
    if (!(v[3] > 0.0)) fail("the opening w must be > 0");
    if (!(v[4] > 0.0)) fail("the jaw size h must be > 0");
    PlanarGrasp g;
    g.x = v[0];
    g.y = v[1];
    g.angle = canonicalAngle(v[2] * kPi / 180.0);
    g.width = v[3];
    g.jaw = v[4];
    g.score = 1.0;
    grasps.push_back(g);
  }
  return grasps;
}

std::vector<PlanarGrasp> readJacquardGrasps(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw JacquardError(path.string() + ": cannot open the grasps file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseJacquardGrasps(ss.str(), path.string());
}

void writeJacquardGrasps(const fs::path& path, const std::vector<PlanarGrasp>& grasps) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out.precision(12);
  for (const PlanarGrasp& g : grasps) {
    out << g.x << ';' << g.y << ';' << canonicalAngle(g.angle) * 180.0 / kPi << ';' << g.width
        << ';' << g.jaw << '\n';
  }
  std::ofstream file(path);
  if (!(file << out.str()) || !file.flush())
    throw JacquardError(path.string() + ": cannot write the grasps file");
}

cv::Mat readJacquardDepth(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw JacquardError(path.string() + ": no such depth file");
  cv::Mat depth = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (depth.empty()) throw JacquardError(path.string() + ": not an image OpenCV can read");
  if (depth.type() != CV_32FC1)
    throw JacquardError(path.string() + ": expected a single-channel 32-bit float depth image");
  return depth;
}

void writeJacquardDepth(const fs::path& path, const cv::Mat& depth) {
  if (depth.empty() || depth.type() != CV_32FC1)
    throw JacquardError(path.string() + ": the depth to write must be CV_32FC1");
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), depth);
  } catch (const cv::Exception& e) {
    throw JacquardError(path.string() + ": " + e.what());
  }
  if (!ok) throw JacquardError(path.string() + ": cannot write the depth TIFF");
}

JacquardSample readJacquardScene(const JacquardScene& scene) {
  JacquardSample sample;
  sample.depth = readJacquardDepth(scene.depthPath());
  sample.grasps = readJacquardGrasps(scene.graspsPath());
  if (scene.has_mask) {
    sample.mask = cv::imread(scene.maskPath().string(), cv::IMREAD_GRAYSCALE);
    if (sample.mask.empty())
      throw JacquardError(scene.maskPath().string() + ": not an image OpenCV can read");
    if (sample.mask.size() != sample.depth.size())
      throw JacquardError(scene.maskPath().string() + ": not the depth image's size");
  }
  return sample;
}

JacquardScene writeJacquardScene(const fs::path& directory, const std::string& prefix,
                                 const JacquardSample& sample) {
  std::error_code ec;
  fs::create_directories(directory, ec);
  if (ec) throw JacquardError(directory.string() + ": cannot create the folder: " + ec.message());
  JacquardScene scene;
  scene.directory = directory;
  scene.prefix = prefix;
  scene.object_id = directory.filename().string();
  writeJacquardDepth(scene.depthPath(), sample.depth);
  writeJacquardGrasps(scene.graspsPath(), sample.grasps);
  if (!sample.mask.empty()) {
    if (!cv::imwrite(scene.maskPath().string(), sample.mask))
      throw JacquardError(scene.maskPath().string() + ": cannot write the mask");
    scene.has_mask = true;
  }
  return scene;
}

JacquardSample resampleSquare(const JacquardSample& sample, int size,
                              DepthResampling depth_resampling) {
  if (size < 1) throw JacquardError("resample: the size must be >= 1");
  if (sample.depth.empty() || sample.depth.rows != sample.depth.cols)
    throw JacquardError("resample: expected a square depth image, got " +
                        std::to_string(sample.depth.cols) + " x " +
                        std::to_string(sample.depth.rows));
  const double s = static_cast<double>(size) / sample.depth.cols;
  JacquardSample out;
  cv::resize(sample.depth, out.depth, cv::Size(size, size), 0, 0,
             depth_resampling == DepthResampling::kArea ? cv::INTER_AREA : cv::INTER_NEAREST);
  if (!sample.mask.empty())
    cv::resize(sample.mask, out.mask, cv::Size(size, size), 0, 0, cv::INTER_NEAREST);
  out.grasps.reserve(sample.grasps.size());
  for (PlanarGrasp g : sample.grasps) {
    g.x = (g.x + 0.5) * s - 0.5;
    g.y = (g.y + 0.5) * s - 0.5;
    g.width *= s;
    g.jaw *= s;
    out.grasps.push_back(g);
  }
  return out;
}

}  // namespace graspldm_ros::planar
