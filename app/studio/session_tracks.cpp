// The session's track edits: propagate, keyframes, merge, split, delete, lock shape.
#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "hmr/body/rotation.h"
#include "hmr/scene/track.h"
#include "hmr/scene/track_export.h"
#include "session.h"

namespace hmr::studio {
namespace {

// A body's global orientation and joints.
struct RootFrame {
  Eigen::Matrix3d rotation;
  JointPositions joints;
};

RootFrame rootFrame(const BodyModel& model, const BodyParams& params) {
  return {axisAngleToMatrix(params.pose.row(0).transpose()), model.forward(params).joints};
}

}  // namespace

std::vector<TrackInfo> Session::tracks() const {
  std::map<std::pair<std::string, int>, TrackInfo> by_id;
  for (std::size_t f = 0; f < doc_->frameCount(); ++f) {
    if (!doc_->isLoaded(f)) continue;
    const std::string sequence = sequenceOf(doc_->frameRef(f).id);
    for (const StudioPerson& p : doc_->frame(f).persons) {
      if (p.result.track_id < 0) continue;
      TrackInfo& t = by_id[{sequence, p.result.track_id}];
      if (t.persons.empty()) t.shape_locked = true;
      t.sequence = sequence;
      t.id = p.result.track_id;
      t.persons.push_back({f, p.result.id});
      t.mean_points += p.result.num_points;
      t.mean_score += p.result.person_score;
      t.edited += p.edited ? 1 : 0;
      t.keyframes += p.keyframe ? 1 : 0;
      t.propagated += p.propagated_from >= 0 ? 1 : 0;
      t.deleted += p.deleted ? 1 : 0;
      t.shape_locked = t.shape_locked && p.shape_locked;
    }
  }
  std::vector<TrackInfo> out;
  for (auto& [id, t] : by_id) {
    const double n = static_cast<double>(t.persons.size());
    t.mean_points /= n;
    t.mean_score /= n;
    out.push_back(std::move(t));
  }
  return out;
}

std::optional<TrackInfo> Session::track(const PersonKey& key) const {
  const StudioPerson* p = person(key);
  if (p == nullptr || p->result.track_id < 0) return std::nullopt;
  const std::string sequence = sequenceOf(doc_->frameRef(key.frame).id);
  for (TrackInfo& t : tracks())
    if (t.id == p->result.track_id && t.sequence == sequence) return std::move(t);
  return std::nullopt;
}

int Session::propagate(const PersonKey& key, int count) {
  const StudioPerson* source = person(key);
  const std::optional<TrackInfo> t = track(key);
  if (source == nullptr || !t || count == 0 || source->userSetCount() == 0 ||
      !source->result.reconstructed)
    return 0;
  std::vector<PersonKey> targets;  // the track's persons within `count` frames of key's
  for (const PersonKey& p : t->persons) {
    const long d = static_cast<long>(p.frame) - static_cast<long>(key.frame);
    if (d != 0 && (count > 0 ? d > 0 && d <= count : d < 0 && d >= count)) targets.push_back(p);
  }
  const BodyModel& model = doc_->model();
  const RootFrame from = rootFrame(model, source->reference);
  // Each correction as a displacement from the reference's joint, in the body's root frame.
  std::vector<Eigen::Vector3d> local(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j)
    local[static_cast<std::size_t>(j)] =
        from.rotation.transpose() * (source->keypoints.row(j) - from.joints.row(j)).transpose();
  const std::array<bool, kNumJoints> set = source->user_set;
  const bool locked = source->shape_locked;
  return editMany(
      fmt::format("Propagate the corrections of person {} over {} frames", key.id, targets.size()),
      targets, true, [&](const PersonKey&, StudioPerson& p) {
        if (!p.result.reconstructed || p.deleted) return;
        const RootFrame to = rootFrame(model, p.reference);
        for (int j = 0; j < kNumJoints; ++j) {
          if (!set[static_cast<std::size_t>(j)]) continue;
          p.keypoints.row(j) =
              to.joints.row(j) + (to.rotation * local[static_cast<std::size_t>(j)]).transpose();
          p.user_set[static_cast<std::size_t>(j)] = true;
        }
        p.edited = true;
        p.propagated_from = static_cast<int>(key.frame);
        if (locked) p.shape_locked = true;
      });
}

bool Session::setKeyframe(const PersonKey& key, bool on) {
  StudioPerson* p = mutablePerson(key);
  if (p == nullptr || p->keyframe == on) return false;
  edit(key, *p,
       fmt::format("{} frame {} of person {}", on ? "Keyframe" : "Unkeyframe",
                   doc_->frameRef(key.frame).id, key.id),
       false, [&](StudioPerson& q) { q.keyframe = on; });
  return true;
}

int Session::interpolateKeyframes(const PersonKey& key) {
  const std::optional<TrackInfo> t = track(key);
  if (!t) return 0;
  std::vector<std::size_t> keys;  // positions of the keyframes in t->persons
  for (std::size_t i = 0; i < t->persons.size(); ++i) {
    const StudioPerson* p = person(t->persons[i]);
    if (p->keyframe && p->result.reconstructed && !p->deleted) keys.push_back(i);
  }
  struct Target {
    PersonKey key;
    JointPositions joints;
    std::array<bool, kNumJoints> set{};
    int from = -1;
  };
  std::vector<Target> targets;
  const BodyModel& model = doc_->model();
  for (std::size_t k = 1; k < keys.size(); ++k) {
    const PersonKey ka = t->persons[keys[k - 1]], kb = t->persons[keys[k]];
    const StudioPerson &a = *person(ka), &b = *person(kb);
    std::array<bool, kNumJoints> set{};
    for (int j = 0; j < kNumJoints; ++j)
      set[static_cast<std::size_t>(j)] =
          a.user_set[static_cast<std::size_t>(j)] || b.user_set[static_cast<std::size_t>(j)];
    if (std::none_of(set.begin(), set.end(), [](bool s) { return s; })) continue;
    for (std::size_t i = keys[k - 1] + 1; i < keys[k]; ++i) {
      const PersonKey key_i = t->persons[i];
      const StudioPerson& p = *person(key_i);
      if (!p.result.reconstructed || p.deleted) continue;
      const double s =
          static_cast<double>(key_i.frame - ka.frame) / static_cast<double>(kb.frame - ka.frame);
      // The keyframes' poses, interpolated, placed on this frame's body (its pelvis).
      BodyParams body = interpolateBody(a.result.params, b.result.params, s);
      const JointPositions joints = model.forward(body).joints;
      const Eigen::Vector3d shift =
          model.forward(p.reference).joints.row(0).transpose() - joints.row(0).transpose();
      targets.push_back(
          {key_i, joints.rowwise() + shift.transpose(), set, static_cast<int>(ka.frame)});
    }
  }
  std::vector<PersonKey> keys_changed;
  for (const Target& x : targets) keys_changed.push_back(x.key);
  return editMany(
      fmt::format("Interpolate {} frames of track {} between keyframes", targets.size(), t->id),
      keys_changed, true, [&](const PersonKey& k, StudioPerson& p) {
        const auto x = std::find_if(targets.begin(), targets.end(),
                                    [&](const Target& y) { return y.key == k; });
        for (int j = 0; j < kNumJoints; ++j) {
          if (!x->set[static_cast<std::size_t>(j)]) continue;
          p.keypoints.row(j) = x->joints.row(j);
          p.user_set[static_cast<std::size_t>(j)] = true;
        }
        p.edited = true;
        p.propagated_from = x->from;
      });
}

bool Session::mergeTracks(const PersonKey& into, const PersonKey& from, std::string* error) {
  const std::optional<TrackInfo> a = track(into), b = track(from);
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!a || !b) return refuse("both persons need a track");
  if (a->id == b->id || a->sequence != b->sequence)
    return refuse(a->id == b->id ? "the same track" : "tracks of different sequences");
  for (const PersonKey& p : a->persons)
    for (const PersonKey& q : b->persons)
      if (p.frame == q.frame)
        return refuse(fmt::format("tracks {} and {} both have a person in frame {}", a->id, b->id,
                                  doc_->frameRef(p.frame).id));
  const int id = a->id;
  return editMany(fmt::format("Merge track {} into track {}", b->id, a->id), b->persons, false,
                  [&](const PersonKey&, StudioPerson& p) {
                    p.result.track_id = id;
                    p.edited = true;
                  }) > 0;
}

int Session::splitTrack(const PersonKey& key) {
  const std::optional<TrackInfo> t = track(key);
  if (!t || t->persons.front() == key) return -1;  // splitting at the first frame changes nothing
  int id = 0;
  for (const TrackInfo& o : tracks()) id = std::max(id, o.id + 1);
  std::vector<PersonKey> later;
  for (const PersonKey& p : t->persons)
    if (p.frame >= key.frame) later.push_back(p);
  editMany(fmt::format("Split track {} at frame {} (new track {})", t->id,
                       doc_->frameRef(key.frame).id, id),
           later, false, [&](const PersonKey&, StudioPerson& p) { p.result.track_id = id; });
  return id;
}

int Session::deleteTrack(const PersonKey& key) {
  const std::optional<TrackInfo> t = track(key);
  if (!t) return 0;
  if (selected_ == key.id && key.frame == frame_) selected_ = -1;
  return editMany(fmt::format("Delete track {} ({} frames)", t->id, t->persons.size()), t->persons,
                  false, [](const PersonKey&, StudioPerson& p) { p.deleted = true; });
}

int Session::lockShape(const PersonKey& key) {
  const StudioPerson* source = person(key);
  const std::optional<TrackInfo> t = track(key);
  if (source == nullptr || !t || !source->result.reconstructed) return 0;
  const Eigen::VectorXd betas = source->result.params.betas;
  return editMany(fmt::format("Lock the shape of track {}", t->id), t->persons, true,
                  [&](const PersonKey&, StudioPerson& p) {
                    p.shape_locked = true;
                    if (p.result.reconstructed && p.reference.betas.size() == betas.size())
                      p.reference.betas = betas;
                  });
}

std::optional<TrackSmoothing> Session::prepareSmoothing(const PersonKey& key) const {
  const std::optional<TrackInfo> t = track(key);
  if (!t) return std::nullopt;
  std::vector<PersonKey> keys;  // the track's bodies, in frame order
  for (const PersonKey& k : t->persons) {
    const StudioPerson* p = person(k);
    if (p != nullptr && p->result.reconstructed && !p->deleted) keys.push_back(k);
  }
  if (keys.size() < 3) return std::nullopt;
  TrackSmoothing s;
  s.track_id = t->id;
  s.bodies = keys.size();
  s.first = keys.front().frame;
  s.frames.resize(keys.back().frame - s.first + 1);
  s.points.points.resize(s.frames.size());
  s.points.prior = doc_->prior();
  s.points.fit = doc_->options().pipeline.fit;
  s.tracks.resize(1);
  s.tracks[0].id = t->id;
  for (const PersonKey& k : keys) {
    const StudioPerson& p = *person(k);
    PersonResult r;
    r.reconstructed = true;
    r.params = p.result.params;
    r.joints = p.result.joints;
    r.vertices = p.result.vertices;
    r.num_points = p.result.num_points;
    r.person_score = p.result.person_score;
    const std::size_t row = k.frame - s.first;
    if (p.userSetCount() > 0) {  // corrected: the most evidence a frame can have; no points
      r.num_points = std::max(r.num_points, 1000);  // (not fitted)
      r.person_score = 1;
    } else {
      s.changed.push_back(k);
      s.shown.push_back(p.result.params);
      s.points.points[row] = {p.result.crop.points};
    }
    s.frames[row].persons.push_back(std::move(r));
    s.tracks[0].frames.push_back(row);
    s.tracks[0].persons.push_back(0);
  }
  if (s.changed.empty()) return std::nullopt;
  s.options.temporal = true;  // as hmr run --temporal; a locked shape stays
  s.options.shape = person(key)->shape_locked;
  return s;
}

void refineSmoothing(TrackSmoothing& s, const BodyModel& model, const Control& control) {
  refineTemporal(s.frames, s.tracks, model, s.options, &s.points, control);
  s.cancelled = control.cancelled();
}

int Session::applySmoothing(const TrackSmoothing& s) {
  if (s.cancelled) return 0;
  std::vector<PersonKey> keys;  // those still as they were when prepared
  for (std::size_t i = 0; i < s.changed.size(); ++i) {
    const StudioPerson* p = person(s.changed[i]);
    if (p != nullptr && !p->deleted && p->userSetCount() == 0 &&
        p->result.params.pose == s.shown[i].pose && p->result.params.transl == s.shown[i].transl &&
        p->result.params.betas == s.shown[i].betas)
      keys.push_back(s.changed[i]);
  }
  const BodyModel& model = doc_->model();
  return editMany(fmt::format("Smooth track {} over {} frames", s.track_id, s.bodies), keys, false,
                  [&](const PersonKey& k, StudioPerson& p) {
                    const PersonResult& r = s.frames[k.frame - s.first].persons[0];
                    p.result.params = p.reference = r.params;
                    p.result.joints = r.joints;
                    p.result.vertices = r.vertices;
                    p.result.self_check_mpere = selfCheckMpere(model, r.params, r.vertices);
                    p.edited = true;
                  });
}

int Session::smoothTrack(const PersonKey& key) {
  std::optional<TrackSmoothing> s = prepareSmoothing(key);
  if (!s) return 0;
  refineSmoothing(*s, doc_->model(), {});
  return applySmoothing(*s);
}

TrackMotion Session::trackMotion(const TrackInfo& track, double framerate) const {
  std::vector<std::string> frame_ids;
  std::map<std::size_t, std::size_t> position;  // document frame -> index in frame_ids
  for (std::size_t f = 0; f < doc_->frameCount(); ++f) {
    if (sequenceOf(doc_->frameRef(f).id) != track.sequence) continue;
    position[f] = frame_ids.size();
    frame_ids.push_back(doc_->frameRef(f).id);
  }
  std::vector<std::pair<std::size_t, BodyParams>> seen;
  for (const PersonKey& key : track.persons) {
    const StudioPerson* p = person(key);
    if (p == nullptr || p->deleted || !p->result.reconstructed) continue;
    BodyParams body = p->result.params;
    body.transl += doc_->frame(key.frame).frame.cloud.origin;
    seen.emplace_back(position.at(key.frame), body);
  }
  return hmr::trackMotion(track.sequence, track.id, seen, frame_ids, {}, framerate);
}

}  // namespace hmr::studio
