// The studio's document: frames, corrections, engine calls, the project file.
#include "document.h"

#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>

#include "hmr/body/keypoints.h"
#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/io/point_cloud.h"

namespace hmr::studio {
namespace {

constexpr const char* kProjectFormat = "hmr-studio-project";
// A locked shape's betas stay within about this of the track's (refit.h's shape term).
constexpr double kLockedShapeSigma = 1e-3;

// The crop the engine sees for a person's box (cached results carry no points).
Crop cropForBox(const StudioFrame& f, const Box3& box, const LocalizeOptions& options) {
  const PersonCandidate c = personInBox(f.frame.cloud, f.ground, box, options);
  return makeCrop(f.frame.cloud, f.ground, c, options);
}

void completeBody(const BodyModel& model, PersonResult& r) {
  if (!r.reconstructed) return;
  const BodyOutput body = model.forward(r.params);
  r.vertices = body.vertices;
  r.joints = body.joints;
}

nlohmann::json personJson(const StudioPerson& p, const FrameSource& source) {
  nlohmann::json j = {{"id", p.result.id},
                      {"source", p.added ? "user" : "engine"},
                      {"deleted", p.deleted},
                      {"edited", p.edited},
                      {"reconstructed", p.result.reconstructed},
                      {"box", boxToJson(p.result.box)},
                      {"num_points", p.result.num_points},
                      {"distance", p.result.distance},
                      {"fit_cost", p.result.fit.final_cost},
                      {"changed_by", p.changed_by},
                      {"changed_at", p.changed_at}};
  if (p.result.reconstructed) {
    j["params"] = bodyParamsToJson(p.result.params);
    j["reference"] = bodyParamsToJson(p.reference);
  }
  j["engine"] = p.result.engine;
  j["person_score"] = p.result.person_score;
  nlohmann::json kp = nlohmann::json::object();
  for (int k = 0; k < kNumJoints; ++k) {
    if (!p.user_set[static_cast<std::size_t>(k)]) continue;
    const Eigen::Vector3d v = p.keypoints.row(k);
    kp[kSmplJointNames[static_cast<std::size_t>(k)]] = {v.x(), v.y(), v.z()};
  }
  j["keypoints"] = kp;
  j["track_id"] = p.result.track_id;
  j["keyframe"] = p.keyframe;
  j["propagated_from"] =
      p.propagated_from >= 0 && static_cast<std::size_t>(p.propagated_from) < source.size()
          ? source.ref(static_cast<std::size_t>(p.propagated_from)).id
          : std::string();
  j["shape_locked"] = p.shape_locked;
  return j;
}

// Checks one saved person (so that a bad project is refused before anything changes).
void checkPersonJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": not an object");
  rejectUnknownKeys(j,
                    {"id",           "source",     "deleted",    "edited",          "reconstructed",
                     "box",          "params",     "keypoints",  "num_points",      "distance",
                     "fit_cost",     "changed_by", "changed_at", "reference",       "engine",
                     "person_score", "track_id",   "keyframe",   "propagated_from", "shape_locked"},
                    where);
  withJsonErrors(where, [&] {
    jsonInt(j.at("id"), where + ": key 'id'");
    const std::string source = j.at("source").get<std::string>();
    if (source != "engine" && source != "user")
      throw InputError(fmt::format("{}: key 'source' must be \"engine\" or \"user\", not \"{}\"",
                                   where, source));
    (void)j.at("deleted").get<bool>();
    (void)j.at("edited").get<bool>();
    boxFromJson(j.at("box"), where + ": key 'box'");
    if (j.contains("params")) bodyParamsFromJson(j.at("params"), where + ": key 'params'");
    if (j.contains("reference")) bodyParamsFromJson(j.at("reference"), where + ": key 'reference'");
    if (j.contains("engine")) (void)j.at("engine").get<std::string>();
    if (j.contains("person_score")) (void)j.at("person_score").get<double>();
    if (j.contains("track_id")) jsonInt(j.at("track_id"), where + ": key 'track_id'");
    if (j.contains("keyframe")) (void)j.at("keyframe").get<bool>();
    if (j.contains("propagated_from")) (void)j.at("propagated_from").get<std::string>();
    if (j.contains("shape_locked")) (void)j.at("shape_locked").get<bool>();
    if (source == "user" && !j.contains("params"))
      throw InputError(where + ": a person added by the user needs 'params'");
    for (const auto& [name, value] : j.at("keypoints").items()) {
      if (!smplJointIndex(name))
        throw InputError(fmt::format("{}: key 'keypoints': unknown joint '{}'", where, name));
      keypointFromJson(value, fmt::format("{}: keypoint '{}'", where, name));
    }
  });
}

void applyPersonJson(const nlohmann::json& j, StudioPerson& p, const FrameSource& source) {
  p.deleted = j.at("deleted").get<bool>();
  p.edited = j.at("edited").get<bool>();
  p.added = j.at("source").get<std::string>() == "user";
  p.changed_by = j.value("changed_by", std::string());
  p.changed_at = j.value("changed_at", std::string());
  p.result.id = jsonInt(j.at("id"), "id");
  p.result.box = boxFromJson(j.at("box"), "box");
  if (j.contains("params")) {
    p.result.params = bodyParamsFromJson(j.at("params"), "params");
    p.result.reconstructed = true;
    p.reference = j.contains("reference") ? bodyParamsFromJson(j.at("reference"), "reference")
                                          : p.result.params;
  }
  if (j.contains("engine")) p.result.engine = j.at("engine").get<std::string>();
  if (j.contains("person_score")) p.result.person_score = j.at("person_score").get<double>();
  p.result.fit.final_cost = j.value("fit_cost", p.result.fit.final_cost);
  if (j.contains("track_id")) p.result.track_id = jsonInt(j.at("track_id"), "track_id");
  p.keyframe = j.value("keyframe", false);
  p.shape_locked = j.value("shape_locked", false);
  p.propagated_from = -1;
  const std::string from = j.value("propagated_from", std::string());
  for (std::size_t i = 0; !from.empty() && i < source.size(); ++i)
    if (source.ref(i).id == from) p.propagated_from = static_cast<int>(i);
  p.user_set.fill(false);
  for (const auto& [name, value] : j.at("keypoints").items()) {
    const int k = *smplJointIndex(name);
    p.user_set[static_cast<std::size_t>(k)] = true;
    p.keypoints.row(k) = keypointFromJson(value, name).transpose();
  }
}

}  // namespace

int StudioPerson::userSetCount() const {
  int n = 0;
  for (bool b : user_set) n += b ? 1 : 0;
  return n;
}

Corrections StudioPerson::corrections() const {
  Corrections c;
  c.set = user_set;
  for (int k = 0; k < kNumJoints; ++k) {
    if (user_set[static_cast<std::size_t>(k)]) c.positions.row(k) = keypoints.row(k);
  }
  return c;
}

bool StudioPerson::sameCorrections(const StudioPerson& o) const {
  return result.id == o.result.id && user_set == o.user_set &&
         corrections().positions == o.corrections().positions &&
         reference.pose == o.reference.pose && reference.betas == o.reference.betas &&
         reference.transl == o.reference.transl;
}

std::string nowIso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Document::Document(std::shared_ptr<const BodyModel> model, std::shared_ptr<const PosePrior> prior,
                   DocumentOptions options)
    : model_(std::move(model)), prior_(std::move(prior)), options_(std::move(options)) {}

void Document::open(const std::filesystem::path& input, const std::filesystem::path& results) {
  FrameSource source(input, results);
  source_ = std::move(source);
  input_ = input;
  frames_.assign(source_.size(), StudioFrame{});
  saved_.clear();
  project_path_.clear();
  modified_ = false;
}

bool Document::hasCachedResult(std::size_t i) const {
  return source_.hasResult(i);
}

StudioFrame Document::loadFrame(std::size_t i, const Control& control) const {
  StudioFrame f;
  f.frame = source_.read(i);
  f.ground = localizePersons(f.frame.cloud, options_.pipeline.localize);
  if (std::optional<FrameResult> cached = source_.result(i)) {
    f.result = std::move(*cached);
  } else {
    f.result = processFrame(f.frame, *model_, prior_.get(), options_.pipeline, control,
                            options_.network, options_.verifier.get());
  }
  for (PersonResult& r : f.result.persons) {
    StudioPerson p;
    if (r.vertices.rows() == 0) completeBody(*model_, r);
    if (r.crop.empty()) r.crop = cropForBox(f, r.box, options_.pipeline.localize).cloud;
    p.reference = r.params;
    p.result = std::move(r);
    f.persons.push_back(std::move(p));
  }
  f.result.persons.clear();
  // The project's corrections for this frame replace the engine's persons.
  if (auto it = saved_.find(source_.ref(i).id); it != saved_.end()) {
    std::vector<StudioPerson> persons;
    for (const nlohmann::json& j : it->second) {
      StudioPerson p;
      const int id = jsonInt(j.at("id"), "id");
      for (const StudioPerson& e : f.persons) {
        if (e.result.id == id && j.at("source") == "engine") p = e;
      }
      applyPersonJson(j, p, source_);
      completeBody(*model_, p.result);
      if (p.result.crop.empty())
        p.result.crop = cropForBox(f, p.result.box, options_.pipeline.localize).cloud;
      if (p.result.engine.empty()) p.result.engine = "user";
      p.result.num_points = static_cast<int>(p.result.crop.size());
      persons.push_back(std::move(p));
    }
    f.persons = std::move(persons);
  }
  f.loaded = true;
  return f;
}

void Document::install(std::size_t i, StudioFrame frame) {
  frames_.at(i) = std::move(frame);
}
bool Document::isLoaded(std::size_t i) const {
  return frames_.at(i).loaded;
}
StudioFrame& Document::frame(std::size_t i) {
  return frames_.at(i);
}
const StudioFrame& Document::frame(std::size_t i) const {
  return frames_.at(i);
}

PersonResult Document::refit(const StudioPerson& person, RefitMode mode,
                             const Control& control) const {
  if (!person.result.reconstructed)
    throw InputError(fmt::format("person {} has no body to refit", person.result.id));
  RefitOptions options = options_.refit;
  if (person.shape_locked) options.shape_sigma = kLockedShapeSigma;
  const RefitResult f =
      refitBody(*model_, prior_.get(), person.reference, person.corrections(),
                person.result.crop.points, options, mode, &person.result.params, control);
  PersonResult r = person.result;
  r.params = f.params;
  r.joints = f.body.joints;
  r.vertices = f.body.vertices;
  r.fit = f.summary;
  r.self_check_mpere = selfCheckMpere(*model_, f.params, f.body.vertices);
  return r;
}

StudioPerson Document::addPersonAt(const StudioFrame& f, const Eigen::Vector3d& seed,
                                   const Control& control) const {
  const PersonCandidate c = personAtSeed(f.frame.cloud, f.ground, seed, options_.pipeline.localize);
  const Crop crop = makeCrop(f.frame.cloud, f.ground, c, options_.pipeline.localize);
  StudioPerson p;
  p.result = reconstructPerson(*model_, prior_.get(), crop, nullptr, nullptr, options_.pipeline,
                               control, options_.network);
  int id = 0;
  for (const StudioPerson& q : f.persons) id = std::max(id, q.result.id + 1);
  p.result.id = id;
  p.reference = p.result.params;
  p.added = true;
  touch(p);
  return p;
}

void Document::touch(StudioPerson& person) const {
  person.changed_by = options_.user;
  person.changed_at = nowIso8601();
}

nlohmann::json Document::projectJson(const std::filesystem::path& project_dir) const {
  auto relative = [&](const std::filesystem::path& p) {
    if (p.empty()) return std::string();
    std::error_code ec;
    const std::filesystem::path r =
        std::filesystem::relative(std::filesystem::absolute(p), project_dir, ec);
    return (ec || r.empty()) ? p.string() : r.string();
  };
  nlohmann::json frames = nlohmann::json::array();
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    const StudioFrame& f = frames_[i];
    if (!f.loaded) {  // not opened this time: keep what the project held
      if (auto it = saved_.find(source_.ref(i).id); it != saved_.end())
        frames.push_back({{"id", source_.ref(i).id}, {"persons", it->second}});
      continue;
    }
    nlohmann::json persons = nlohmann::json::array();
    for (const StudioPerson& p : f.persons) persons.push_back(personJson(p, source_));
    frames.push_back(
        {{"id", source_.ref(i).id},
         {"origin", {f.frame.cloud.origin.x(), f.frame.cloud.origin.y(), f.frame.cloud.origin.z()}},
         {"persons", persons}});
  }
  return {{"format", kProjectFormat},
          {"version", kProjectVersion},
          {"input", relative(input_)},
          {"results", relative(source_.resultsDir())},
          {"body_model", model_->data().name},
          {"saved_at", nowIso8601()},
          {"frames", frames}};
}

void Document::saveProject(const std::filesystem::path& path) {
  std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  writeJsonFile(path, projectJson(dir));
  project_path_ = path;
  modified_ = false;
}

void Document::loadProject(const std::filesystem::path& path) {
  const nlohmann::json j = readJsonFile(path);
  const std::string what = path.string();
  if (!j.is_object() || j.value("format", std::string()) != kProjectFormat)
    throw InputError(what +
                     ": not an HMR Studio project (key 'format' is not \"hmr-studio-project\")");
  withJsonErrors(what, [&] {
    const int version = jsonInt(j.at("version"), what + ": key 'version'");
    if (version < 1 || version > kProjectVersion)
      throw InputError(fmt::format("{}: project version {} (this studio reads versions 1 to {})",
                                   what, version, kProjectVersion));
  });
  rejectUnknownKeys(
      j, {"format", "version", "input", "results", "body_model", "saved_at", "frames"}, what);
  std::filesystem::path input, results;
  std::map<std::string, nlohmann::json> saved;
  withJsonErrors(what, [&] {
    const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
    auto resolve = [&](const std::string& s) {
      if (s.empty()) return std::filesystem::path();
      const std::filesystem::path p(s);
      return p.is_absolute() ? p : dir / p;
    };
    input = resolve(j.at("input").get<std::string>());
    results = resolve(j.value("results", std::string()));
    const std::string model = j.value("body_model", std::string());
    if (!model.empty() && model != model_->data().name)
      throw InputError(
          fmt::format("{}: made with body model '{}', but '{}' is loaded (pass "
                      "--model)",
                      what, model, model_->data().name));
    const nlohmann::json& frames = j.at("frames");
    if (!frames.is_array()) throw InputError(what + ": key 'frames' is not an array");
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::string where = fmt::format("{}: frames[{}]", what, i);
      const std::string id = frames[i].at("id").get<std::string>();
      const nlohmann::json& persons = frames[i].at("persons");
      if (!persons.is_array()) throw InputError(where + ": key 'persons' is not an array");
      for (std::size_t k = 0; k < persons.size(); ++k)
        checkPersonJson(persons[k], fmt::format("{}: persons[{}]", where, k));
      saved[id] = persons;
    }
  });
  if (!std::filesystem::exists(input))
    throw InputError(fmt::format("{}: its input {} does not exist", what, input.string()));
  if (!results.empty() && !std::filesystem::is_directory(results)) results.clear();
  open(input, results);
  saved_ = std::move(saved);
  project_path_ = path;
}

void exportParams(const std::filesystem::path& path, const BodyParams& params) {
  if (path.extension() == ".json") {
    writeJsonFile(path, bodyParamsToJson(params));
    return;
  }
  std::vector<double> orient(3), body(69),
      betas(params.betas.data(), params.betas.data() + params.betas.size());
  for (int c = 0; c < 3; ++c) orient[static_cast<std::size_t>(c)] = params.pose(0, c);
  for (int k = 1; k < kNumJoints; ++k)
    for (int c = 0; c < 3; ++c) body[static_cast<std::size_t>(3 * (k - 1) + c)] = params.pose(k, c);
  NpzArchive npz;
  npz["global_orient"] = NpyArray::fromValues<double>({1, 3}, orient);
  npz["body_pose"] = NpyArray::fromValues<double>({1, 69}, body);
  npz["betas"] = NpyArray::fromValues<double>({1, betas.size()}, betas);
  npz["transl"] = NpyArray::fromValues<double>(
      {1, 3}, {params.transl.x(), params.transl.y(), params.transl.z()});
  writeNpz(path, npz);
}

void exportKeypoints(const std::filesystem::path& path, const StudioPerson& person) {
  nlohmann::json j = {{"body_joints", jointsToJson(person.result.joints)}};
  nlohmann::json user = nlohmann::json::object();
  for (int k = 0; k < kNumJoints; ++k) {
    if (!person.user_set[static_cast<std::size_t>(k)]) continue;
    const Eigen::Vector3d v = person.keypoints.row(k);
    user[kSmplJointNames[static_cast<std::size_t>(k)]] = {v.x(), v.y(), v.z()};
  }
  j["joints"] = user;
  writeJsonFile(path, j);
}

void exportMetricsCsv(const std::filesystem::path& path, const Document& document) {
  std::ostringstream out;
  out << "frame,person,points,distance_m,engine,fit_cost,person_score,self_mpere,edited,deleted\n";
  for (std::size_t i = 0; i < document.frameCount(); ++i) {
    if (!document.isLoaded(i)) continue;
    for (const StudioPerson& p : document.frame(i).persons) {
      out << fmt::format("{},{},{},{:.3f},{},{:.5g},{:.3f},{:.4f},{},{}\n", document.frameRef(i).id,
                         p.result.id, p.result.num_points, p.result.distance, p.result.engine,
                         p.result.fit.final_cost, p.result.person_score, p.result.self_check_mpere,
                         p.edited ? 1 : 0, p.deleted ? 1 : 0);
    }
  }
  writeFileAtomically(path, out.str());
}

}  // namespace hmr::studio

namespace hmr::studio {

void exportPerson(const std::filesystem::path& dir, const std::string& frame_id,
                  const StudioPerson& person, const BodyModel& model) {
  if (!person.result.reconstructed)
    throw InputError(fmt::format("person {} has no body to export", person.result.id));
  createDirectories(dir);
  const std::string stem = fmt::format("{}_person{}", frame_id, person.result.id);
  exportParams(dir / (stem + ".npz"), person.result.params);
  exportParams(dir / (stem + ".json"), person.result.params);
  writeMesh(dir / (stem + ".obj"), person.result.vertices, model.data().faces);
  exportKeypoints(dir / (stem + "_keypoints.json"), person);
  exportParams(dir / (stem + "_engine.json"), person.reference);
  PointCloud crop = person.result.crop;  // in the parameters' coordinates (the frame's origin off)
  crop.origin.setZero();
  writePcd(dir / (stem + "_points.pcd"), crop);
}

}  // namespace hmr::studio
