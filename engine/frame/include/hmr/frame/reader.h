#pragma once
// Readers for LiDAR frames and dataset layouts, behind one interface, found in a registry.
//
// A FrameReader reads one file into a Frame. The registry picks the reader with the highest
// score for a file (0 = cannot read; a reader checks the content, e.g. a magic number, and
// uses the extension only to break ties). A DatasetLayout turns a dataset folder into an
// ordered list of frames with their annotation files.
//
// Readers live in plugins/<name>/; each defines `void registerPlugin_<name>(ReaderRegistry&)`
// adding its readers and layouts, and the generated hmr::registerBuiltinReaders() calls them
// all (hmr/plugins/builtin_readers.h, library hmr_plugins). Registration is explicit, never a
// static initialiser that a static link may drop: programs call hmr::builtinReaders() once
// before reading through ReaderRegistry::global(). See plugins/README.md.
//
// Bad input is normal: readers throw hmr::InputError naming the file and the byte offset or
// field; points with NaN/Inf coordinates are dropped and counted; a cloud over
// ReadOptions::max_points is refused before it is allocated.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hmr/frame/frame.h"
#include "hmr/io/mapped_file.h"

namespace hmr {

template <class T>
class JsonFields;  // hmr/io/json_file.h

struct ReadOptions {
  // Clouds with more points are refused (memory stays bounded: about 40 bytes a point while
  // reading, so 20 M points stay under 1 GB).
  std::size_t max_points = 20'000'000;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const ReadOptions&) const = default;
};
// As JSON ({"max_points"}); reading starts from the defaults, takes the keys present and checks
// the result (hmr::InputError naming `what` and the key; unknown keys are refused).
nlohmann::json toJson(const ReadOptions& options);
ReadOptions readOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<ReadOptions>& readOptionsFields();

class FrameReader {
 public:
  virtual ~FrameReader() = default;
  virtual std::string name() const = 0;
  virtual std::vector<std::string> extensions() const = 0;  // lower case, with the dot
  // How well this reader fits the file: 0 cannot read it; the highest score wins. `head` holds
  // the file's first bytes (up to 4 KiB).
  virtual int score(const std::filesystem::path& path, std::string_view head) const = 0;
  virtual Frame read(const std::filesystem::path& path, const ReadOptions& options) const = 0;
};

// One frame of a dataset: the cloud file, an id unique in the dataset (used to name results),
// and how to add the dataset's annotations to the frame once read.
struct FrameRef {
  std::filesystem::path cloud;
  std::string id;
  std::function<void(Frame&)> annotate;  // may be empty
};

class DatasetLayout {
 public:
  virtual ~DatasetLayout() = default;
  virtual std::string name() const = 0;
  virtual int score(const std::filesystem::path& dir) const = 0;  // 0: not this layout
  virtual std::vector<FrameRef> frames(const std::filesystem::path& dir) const = 0;
};

class ReaderRegistry {
 public:
  // The registry enumerateFrames and batch runs use; it starts empty (see the top of this file).
  static ReaderRegistry& global();
  void add(std::unique_ptr<FrameReader> reader);
  void add(std::unique_ptr<DatasetLayout> layout);
  const std::vector<std::unique_ptr<FrameReader>>& readers() const { return readers_; }
  const std::vector<std::unique_ptr<DatasetLayout>>& layouts() const { return layouts_; }

  // The best reader for `path`; InputError listing the known formats when none can read it.
  const FrameReader& readerFor(const std::filesystem::path& path) const;
  const FrameReader* find(const std::string& name) const;  // by name(), or null
  Frame read(const std::filesystem::path& path, const ReadOptions& options = {}) const;
  // The best layout for a folder, or null (then the folder is a plain sequence).
  const DatasetLayout* layoutFor(const std::filesystem::path& dir) const;
  bool hasReaderFor(const std::filesystem::path& path) const;

 private:
  std::vector<std::unique_ptr<FrameReader>> readers_;
  std::vector<std::unique_ptr<DatasetLayout>> layouts_;
};

// What `hmr run INPUT` processes: a file is one frame; a folder with a known layout its frames;
// any other folder a sequence of the readable files in it, in natural order of their names
// (frame2 before frame10). Throws InputError when there is nothing to read.
std::vector<FrameRef> enumerateFrames(const std::filesystem::path& input,
                                      std::string* layout_name = nullptr);

// ---- Helpers for readers ----

// The first bytes of a file (for scores); empty when it cannot be opened.
std::string readFileHead(const std::filesystem::path& path, std::size_t bytes = 4096);
std::uintmax_t fileSize(const std::filesystem::path& path);  // InputError when missing

// Builds a Frame's cloud: refuses counts over the limit up front (checkPointLimit, in
// hmr/io/point_cloud.h, with ReadOptions::max_points), drops non-finite points, and keeps exact
// coordinates: points are stored relative to the cloud's origin, the difference taken in double
// (file coordinates = origin + point, see PointCloud). A reader that knows a good origin (the LAS
// reader: the centre of the header's bounds) sets it before the first add(); otherwise the first
// plausible point chooses it (automaticOrigin: that point rounded to whole metres when a
// coordinate exceeds 1e4 m, else zero), so large coordinates keep millimetres from any reader.
class CloudBuilder {
 public:
  CloudBuilder(const std::filesystem::path& path, std::size_t expected_points,
               const ReadOptions& options, bool with_intensity, bool with_label = false);
  // Before the first add() only (a programming error otherwise).
  void setOrigin(const Eigen::Vector3d& origin);
  // File coordinates. Non-finite ones, or ones whose offset from the origin is beyond float's
  // range, drop the point (counted).
  void add(double x, double y, double z, double intensity = 0, std::uint32_t label = 0);
  Frame finish(std::string reader_name);

 private:
  Frame frame_;
  bool with_intensity_, with_label_;
  bool origin_chosen_ = false;
};

// Frames of layouts that keep clouds in one folder and per-frame annotation files in another:
// `clouds/<stem>.<any readable extension>` paired with `annotations/<stem><annotation_ext>`
// (stems match exactly or as numbers, so 000012.pcd pairs with 12.json), in natural order.
// Frames without an annotation file get none. Ids are `id_prefix` + the cloud stem.
std::vector<FrameRef> pairedFrames(
    const std::filesystem::path& clouds, const std::filesystem::path& annotations,
    const std::string& annotation_ext, const std::string& id_prefix,
    const std::function<void(const std::filesystem::path& annotation, Frame&)>& annotate);

// Natural order: digit runs compare as numbers.
bool naturalLess(const std::string& a, const std::string& b);

}  // namespace hmr
