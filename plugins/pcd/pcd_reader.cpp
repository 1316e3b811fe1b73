// PCD frames (ascii, binary, binary_compressed). The header is checked here against the file
// first (PCL trusts it, so a lying one could make it read past the end); binary data is then
// parsed by PCL, ascii data here (PCL's ascii reader crashes on malformed lines).
#include <fmt/format.h>

#include <charconv>
#include <sstream>

#include "hmr/core/error.h"
#include "hmr/io/point_cloud.h"
#include "hmr/scene/reader.h"

namespace hmr {
namespace {

struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<std::size_t> sizes, counts;
  std::vector<std::string> types;
  std::uint64_t width = 0, height = 0, points = 0;
  std::string data;
  std::size_t data_offset = 0;  // first byte after the DATA line
  std::size_t pointStep() const {
    std::size_t s = 0;
    for (std::size_t i = 0; i < sizes.size(); ++i) s += sizes[i] * counts[i];
    return s;
  }
};

std::uint64_t parseCount(const std::string& file, const std::string& key, std::istringstream& in,
                         std::size_t offset) {
  std::string token;
  in >> token;
  try {
    std::size_t used = 0;
    const long long v = std::stoll(token, &used);
    if (used == token.size() && v >= 0) return static_cast<std::uint64_t>(v);
  } catch (const std::exception&) {
  }
  throw InputError(fmt::format("{}: PCD header field {} at offset {} is not a count: '{}'", file,
                               key, offset, token));
}

PcdHeader parseHeader(const MappedFile& m) {
  const std::string file = m.path().string();
  PcdHeader h;
  std::size_t pos = 0;
  bool have_points = false;
  const auto* bytes = reinterpret_cast<const char*>(m.data());
  while (pos < m.size() && h.data.empty()) {
    std::size_t end = pos;
    while (end < m.size() && bytes[end] != '\n') ++end;
    if (end - pos > 4096)
      throw InputError(fmt::format("{}: PCD header line at offset {} is too long", file, pos));
    std::string line(bytes + pos, end - pos);
    const std::size_t line_offset = pos;
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string key;
    in >> key;
    if (key == "FIELDS") {
      for (std::string f; in >> f;) h.fields.push_back(f);
    } else if (key == "SIZE" || key == "COUNT") {
      auto& v = key == "SIZE" ? h.sizes : h.counts;
      for (std::string f; in >> f;) {
        std::istringstream one(f);
        v.push_back(static_cast<std::size_t>(parseCount(file, key, one, line_offset)));
      }
    } else if (key == "WIDTH") {
      h.width = parseCount(file, key, in, line_offset);
    } else if (key == "HEIGHT") {
      h.height = parseCount(file, key, in, line_offset);
    } else if (key == "POINTS") {
      h.points = parseCount(file, key, in, line_offset);
      have_points = true;
    } else if (key == "DATA") {
      in >> h.data;
      if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
        throw InputError(
            fmt::format("{}: PCD DATA '{}' at offset {} is not ascii, binary or binary_compressed",
                        file, h.data, line_offset));
    } else if (key == "TYPE") {
      for (std::string t; in >> t;) h.types.push_back(t);
    } else if (key != "VERSION" && key != "VIEWPOINT") {
      throw InputError(fmt::format("{}: unknown PCD header line at offset {}: '{}'", file,
                                   line_offset, line.substr(0, 60)));
    }
  }
  if (h.data.empty())
    throw InputError(file + ": PCD header has no DATA line (truncated or not a PCD file)");
  h.data_offset = std::min(pos, m.size());
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.fields.empty() || h.sizes.size() != h.fields.size() || h.counts.size() != h.fields.size())
    throw InputError(fmt::format("{}: PCD header lists {} FIELDS, {} SIZE and {} COUNT entries",
                                 file, h.fields.size(), h.sizes.size(), h.counts.size()));
  if (h.types.empty()) h.types.assign(h.fields.size(), "F");
  if (h.types.size() != h.fields.size())
    throw InputError(fmt::format("{}: PCD header lists {} FIELDS but {} TYPE entries", file,
                                 h.fields.size(), h.types.size()));
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    const std::string& t = h.types[k];
    const std::size_t sz = h.sizes[k];
    const bool ok = (t == "F" && (sz == 4 || sz == 8)) ||
                    ((t == "U" || t == "I") && (sz == 1 || sz == 2 || sz == 4 || sz == 8));
    if (!ok)
      throw InputError(
          fmt::format("{}: PCD field '{}' has TYPE '{}' with SIZE {} (F 4/8, U or I 1/2/4/8)", file,
                      h.fields[k], t.substr(0, 8), sz));
    if (h.counts[k] < 1 || h.counts[k] > 4096)
      throw InputError(
          fmt::format("{}: PCD field '{}' has COUNT {} (1-4096)", file, h.fields[k], h.counts[k]));
  }
  if (h.height == 0) h.height = 1;
  if (!have_points) h.points = h.width * h.height;
  if (h.points != h.width * h.height)
    throw InputError(fmt::format("{}: PCD header says POINTS {} but WIDTH x HEIGHT is {} x {}",
                                 file, h.points, h.width, h.height));
  return h;
}

void checkData(const MappedFile& m, const PcdHeader& h) {
  const std::string file = m.path().string();
  const std::uint64_t need = h.points * h.pointStep();
  if (h.data == "binary") {
    if (h.points > 0 && h.pointStep() > 0 && (m.size() - h.data_offset) / h.pointStep() < h.points)
      throw InputError(
          fmt::format("{}: PCD header says {} points ({} bytes from offset {}), but the file ends "
                      "after {} bytes of data",
                      file, h.points, need, h.data_offset, m.size() - h.data_offset));
  } else if (h.data == "binary_compressed") {
    const auto compressed = m.get<std::uint32_t>(h.data_offset, "PCD compressed size");
    const auto raw = m.get<std::uint32_t>(h.data_offset + 4, "PCD uncompressed size");
    if (raw != need)
      throw InputError(
          fmt::format("{}: PCD header says {} points ({} bytes) but the compressed block at offset "
                      "{} unpacks to {} bytes",
                      file, h.points, need, h.data_offset, raw));
    m.require(h.data_offset + 8, compressed, "the PCD compressed block");
  } else {
    std::uint64_t lines = 0;
    bool in_line = false;
    for (std::size_t i = h.data_offset; i < m.size(); ++i) {
      const char c = static_cast<char>(m.data()[i]);
      if (c == '\n') {
        lines += in_line ? 1 : 0;
        in_line = false;
      } else if (c != '\r' && c != ' ') {
        in_line = true;
      }
    }
    lines += in_line ? 1 : 0;
    if (lines < h.points)
      throw InputError(fmt::format(
          "{}: PCD header says {} points but the ascii data from offset {} has {} lines", file,
          h.points, h.data_offset, lines));
  }
}

class PcdReader final : public FrameReader {
 public:
  std::string name() const override { return "pcd"; }
  std::vector<std::string> extensions() const override { return {".pcd"}; }
  int score(const std::filesystem::path&, std::string_view head) const override {
    for (const char* key : {"\nFIELDS ", "\nVERSION ", "# .PCD"}) {
      if (head.find(key) != std::string_view::npos) return 10;
    }
    return head.rfind("VERSION", 0) == 0 || head.rfind("FIELDS", 0) == 0 ? 10 : 0;
  }
  Frame read(const std::filesystem::path& path, const ReadOptions& options) const override {
    std::size_t points = 0;
    {
      const MappedFile m(path);
      const PcdHeader h = parseHeader(m);
      checkPointLimit(path, h.points, options);
      checkData(m, h);
      if (h.data == "ascii") return readAscii(m, h, options);
      points = h.points;
    }
    const PointCloud raw = readPcd(path);
    CloudBuilder b(path, points, options, !raw.intensity.empty(), !raw.label.empty());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const auto& p = raw.points[i];
      b.add(p.x(), p.y(), p.z(), raw.intensity.empty() ? 0.0f : raw.intensity[i],
            raw.label.empty() ? 0 : raw.label[i]);
    }
    return b.finish(name());
  }

 private:
  // ASCII data is parsed here, not by PCL: PCL's ascii reader crashes on malformed lines
  // (found by fuzzing). One line per point, every field's COUNT values.
  Frame readAscii(const MappedFile& m, const PcdHeader& h, const ReadOptions& options) const {
    const std::string file = m.path().string();
    auto column = [&](const char* field) -> int {
      int col = 0;
      for (std::size_t k = 0; k < h.fields.size(); ++k) {
        if (h.fields[k] == field) return col;
        col += static_cast<int>(h.counts[k]);
      }
      return -1;
    };
    const int cx = column("x"), cy = column("y"), cz = column("z"), ci = column("intensity"),
              cl = column("label");
    if (cx < 0 || cy < 0 || cz < 0) throw InputError(file + ": PCD lacks x, y or z fields");
    std::size_t width = 0;
    for (const std::size_t c : h.counts) width += c;
    CloudBuilder b(m.path(), static_cast<std::size_t>(h.points), options, ci >= 0, cl >= 0);
    const char* text = reinterpret_cast<const char*>(m.data());
    std::size_t pos = h.data_offset, line_no = 0;
    std::vector<double> values(width);
    for (std::uint64_t i = 0; i < h.points;) {
      std::size_t end = pos;
      while (end < m.size() && text[end] != '\n') ++end;
      ++line_no;
      std::size_t k = 0, q = pos;
      bool blank = true;
      while (q < end) {
        while (q < end && (text[q] == ' ' || text[q] == '\t' || text[q] == '\r')) ++q;
        if (q >= end) break;
        std::size_t e = q;
        while (e < end && text[e] != ' ' && text[e] != '\t' && text[e] != '\r') ++e;
        blank = false;
        double v = 0;
        const auto r = std::from_chars(text + q, text + e, v);
        if (k >= width || r.ptr != text + e)
          throw InputError(
              fmt::format("{}: PCD ascii data line {} (offset {}): expected {} numbers", file,
                          line_no, pos, width));
        values[k++] = v;
        q = e;
      }
      pos = end + 1;
      if (blank) {
        if (end >= m.size()) break;
        continue;
      }
      if (k != width)
        throw InputError(
            fmt::format("{}: PCD ascii data line {} (offset {}): {} numbers, expected {}", file,
                        line_no, pos, k, width));
      const double label = cl >= 0 ? values[static_cast<std::size_t>(cl)] : 0;
      b.add(values[static_cast<std::size_t>(cx)], values[static_cast<std::size_t>(cy)],
            values[static_cast<std::size_t>(cz)],
            ci >= 0 ? values[static_cast<std::size_t>(ci)] : 0.0,
            label >= 0 && label < 4.0e9 ? static_cast<std::uint32_t>(label) : 0u);
      ++i;
    }
    return b.finish(name());
  }
};

}  // namespace
}  // namespace hmr

HMR_REGISTER_READER(hmr::PcdReader)
