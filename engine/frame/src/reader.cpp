#include "hmr/frame/reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"

namespace hmr {

std::string ReadOptions::Check() const {
  return OptionCheck()
      .require(max_points >= 1, "max_points", "be >= 1", static_cast<double>(max_points))
      .problem();
}

const JsonFields<ReadOptions>& readOptionsFields() {
  static const JsonFields<ReadOptions> fields =
      JsonFields<ReadOptions>().add("max_points", &ReadOptions::max_points);
  return fields;
}

nlohmann::json toJson(const ReadOptions& options) {
  nlohmann::json j;
  readOptionsFields().write(options, j);
  return j;
}

ReadOptions readOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(readOptionsFields(), json, what);
}

ReaderRegistry& ReaderRegistry::global() {
  static ReaderRegistry registry;
  return registry;
}

void ReaderRegistry::add(std::unique_ptr<FrameReader> reader) {
  readers_.push_back(std::move(reader));
}

void ReaderRegistry::add(std::unique_ptr<DatasetLayout> layout) {
  layouts_.push_back(std::move(layout));
}

namespace {

std::string lowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool claimsExtension(const FrameReader& reader, const std::string& ext) {
  const auto exts = reader.extensions();
  return std::find(exts.begin(), exts.end(), ext) != exts.end();
}

}  // namespace

const FrameReader& ReaderRegistry::readerFor(const std::filesystem::path& path) const {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(file + ": no such file");
  const std::string head = readFileHead(path);
  const std::string ext = lowerExtension(path);
  const FrameReader* best = nullptr;
  int best_score = 0;
  for (const auto& r : readers_) {
    // The content decides; the extension breaks ties.
    const int s = r->score(path, head) * 2 + (claimsExtension(*r, ext) ? 1 : 0);
    if (s > 1 && s > best_score) {
      best = r.get();
      best_score = s;
    }
  }
  if (best != nullptr) return *best;
  std::string known;
  for (const auto& r : readers_) {
    std::string exts;
    for (const auto& e : r->extensions()) exts += (exts.empty() ? "" : " ") + e;
    known += fmt::format("{}{} ({})", known.empty() ? "" : ", ", r->name(), exts);
  }
  if (head.empty()) throw InputError(file + ": the file is empty");
  throw InputError(fmt::format("{}: no reader recognises this file; known formats: {}", file,
                               known.empty() ? "none registered (hmr::builtinReaders())" : known));
}

const FrameReader* ReaderRegistry::find(const std::string& name) const {
  for (const auto& r : readers_) {
    if (r->name() == name) return r.get();
  }
  return nullptr;
}

bool ReaderRegistry::hasReaderFor(const std::filesystem::path& path) const {
  const std::string ext = lowerExtension(path);
  return std::any_of(readers_.begin(), readers_.end(),
                     [&](const auto& r) { return claimsExtension(*r, ext); });
}

Frame ReaderRegistry::read(const std::filesystem::path& path, const ReadOptions& options) const {
  const FrameReader& reader = readerFor(path);
  Frame frame = reader.read(path, options);
  frame.source = path;
  frame.reader = reader.name();
  return frame;
}

const DatasetLayout* ReaderRegistry::layoutFor(const std::filesystem::path& dir) const {
  const DatasetLayout* best = nullptr;
  int best_score = 0;
  for (const auto& l : layouts_) {
    const int s = l->score(dir);
    if (s > best_score) {
      best = l.get();
      best_score = s;
    }
  }
  return best;
}

std::vector<FrameRef> enumerateFrames(const std::filesystem::path& input,
                                      std::string* layout_name) {
  const ReaderRegistry& registry = ReaderRegistry::global();
  std::error_code ec;
  std::vector<FrameRef> out;
  if (std::filesystem::is_regular_file(input, ec)) {
    if (layout_name != nullptr) *layout_name = "file";
    out.push_back({input, input.stem().string(), {}});
    return out;
  }
  if (!std::filesystem::is_directory(input, ec))
    throw InputError(input.string() + ": no such file or folder");
  if (const DatasetLayout* layout = registry.layoutFor(input)) {
    if (layout_name != nullptr) *layout_name = layout->name();
    out = layout->frames(input);
    if (out.empty())
      throw InputError(
          fmt::format("{}: a {} dataset without frames", input.string(), layout->name()));
    return out;
  }
  if (layout_name != nullptr) *layout_name = "sequence";
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(input, ec)) {
    if (e.is_regular_file() && registry.hasReaderFor(e.path())) files.push_back(e.path());
  }
  if (ec)
    throw InputError(fmt::format("{}: cannot list the folder: {}", input.string(), ec.message()));
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    return naturalLess(a.filename().string(), b.filename().string());
  });
  for (const auto& f : files) out.push_back({f, f.stem().string(), {}});
  if (out.empty())
    throw InputError(input.string() +
                     ": no readable frames in this folder (and no known dataset layout)");
  return out;
}

std::string readFileHead(const std::filesystem::path& path, std::size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string head(bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(bytes));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  return head;
}

std::uintmax_t fileSize(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec)
    throw InputError(fmt::format("{}: cannot read the file: {}", path.string(), ec.message()));
  return size;
}

CloudBuilder::CloudBuilder(const std::filesystem::path& path, std::size_t expected_points,
                           const ReadOptions& options, bool with_intensity, bool with_label)
    : with_intensity_(with_intensity), with_label_(with_label) {
  checkPointLimit(path, expected_points, options.max_points);
  frame_.source = path;
  frame_.cloud.points.reserve(expected_points);
  if (with_intensity) frame_.cloud.intensity.reserve(expected_points);
}

void CloudBuilder::setOrigin(const Eigen::Vector3d& origin) {
  check(frame_.points_in_file == 0, "CloudBuilder::setOrigin after the first point");
  check(origin.allFinite(), "CloudBuilder::setOrigin: the origin must be finite");
  frame_.cloud.origin = origin;
  origin_chosen_ = true;
}

void CloudBuilder::add(double x, double y, double z, double intensity, std::uint32_t label) {
  ++frame_.points_in_file;
  constexpr double kMax = std::numeric_limits<float>::max();
  if (!origin_chosen_) {
    if (const auto origin = automaticOrigin({x, y, z})) {
      // Points kept before the first plausible one (beyond 1e9 m) move to the origin too.
      for (auto& p : frame_.cloud.points)
        for (int k = 0; k < 3; ++k)
          p[k] = static_cast<float>(std::clamp(p[k] - (*origin)[k], -kMax, kMax));
      frame_.cloud.origin = *origin;
      origin_chosen_ = true;
    }
  }
  const Eigen::Vector3d& o = frame_.cloud.origin;
  x -= o.x();
  y -= o.y();
  z -= o.z();
  if (!(std::abs(x) <= kMax && std::abs(y) <= kMax && std::abs(z) <= kMax)) {
    ++frame_.dropped_non_finite;
    return;
  }
  frame_.cloud.points.emplace_back(static_cast<float>(x), static_cast<float>(y),
                                   static_cast<float>(z));
  if (with_intensity_)
    frame_.cloud.intensity.push_back(std::abs(intensity) <= kMax ? static_cast<float>(intensity)
                                                                 : 0.0f);
  if (with_label_) frame_.cloud.label.push_back(label);
}

Frame CloudBuilder::finish(std::string reader_name) {
  frame_.reader = std::move(reader_name);
  return std::move(frame_);
}

bool naturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::string na = a.substr(i, ie - i), nb = b.substr(j, je - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace hmr

namespace hmr {
namespace {

std::string numericKey(const std::string& stem) {
  const bool digits = !stem.empty() && std::all_of(stem.begin(), stem.end(), [](unsigned char c) {
    return std::isdigit(c) != 0;
  });
  if (!digits) return stem;
  const std::size_t nz = stem.find_first_not_of('0');
  return nz == std::string::npos ? "0" : stem.substr(nz);
}

}  // namespace

std::vector<FrameRef> pairedFrames(
    const std::filesystem::path& clouds, const std::filesystem::path& annotations,
    const std::string& annotation_ext, const std::string& id_prefix,
    const std::function<void(const std::filesystem::path& annotation, Frame&)>& annotate) {
  std::map<std::string, std::filesystem::path> by_key;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(annotations, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() > annotation_ext.size() &&
        name.compare(name.size() - annotation_ext.size(), annotation_ext.size(), annotation_ext) ==
            0)
      by_key[numericKey(name.substr(0, name.size() - annotation_ext.size()))] = e.path();
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(clouds, ec)) {
    if (e.is_regular_file() && ReaderRegistry::global().hasReaderFor(e.path()))
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    return naturalLess(a.filename().string(), b.filename().string());
  });
  std::vector<FrameRef> out;
  for (const auto& f : files) {
    FrameRef ref{f, id_prefix + f.stem().string(), {}};
    const auto it = by_key.find(numericKey(f.stem().string()));
    if (it != by_key.end()) {
      const std::filesystem::path ann = it->second;
      ref.annotate = [annotate, ann](Frame& frame) {
        withJsonErrors(ann.string(), [&] { annotate(ann, frame); });
      };
    }
    out.push_back(std::move(ref));
  }
  return out;
}

}  // namespace hmr
