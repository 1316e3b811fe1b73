#pragma once
// The studio's editing session, without Qt: the document, the selection, the edits with their
// undo history, and the refit scheduler. The window only observes it.
//
// Edits: each one is one undo step holding its own before- and after-state of one person
// (frame, person id), whether or not its refit has finished. A state whose corrections changed
// carries refit_pending until its final refit replaces the body; the body of a state depends
// only on its reference, its corrections and its points (hmr/solve/refit.h), so a refit that
// finishes updates every state in the history with the same corrections, and a state applied
// by undo or redo with refit_pending gets its refit queued again.
//
// Refits run on one worker thread. Each person has at most one pending job: a newer request
// for the same person supersedes only that person's pending job (and cancels its running one);
// other persons' jobs are untouched. A result is applied only when the person still has the
// corrections the job was made for (undo, redo, delete or a newer edit discard it cleanly).
// Results are applied on the owner's thread by pump(); `on_work` (set by the owner) is called
// from the worker when a result is waiting, so that the owner can schedule pump() (the window
// posts it to the Qt event loop; tests call waitIdle()).
//
// Drags: beginDrag() .. dragTo()* .. endDrag() is one edit; dragTo() queues a fast drag refit
// (from the body shown) and endDrag() the final one.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "document.h"
#include "hmr/scene/track.h"
#include "hmr/scene/track_export.h"

namespace hmr::studio {

struct PersonKey {
  std::size_t frame = 0;
  int id = -1;
  bool operator==(const PersonKey&) const = default;
};

// One person's state before and after an edit (empty: the person does not exist).
struct PersonChange {
  PersonKey key;
  std::optional<StudioPerson> before, after;
};

// One undo step: one person, or many (a track edit changes the persons of many frames).
struct Edit {
  std::string text;
  std::vector<PersonChange> changes;
  // The frame the edit was made on (undo and redo show it): a track edit's is the frame shown
  // when it was made, which it may not change itself (a propagation from it).
  std::optional<std::size_t> made_on;
  std::size_t frame() const { return made_on ? *made_on : changes.front().key.frame; }
};

// A track: the persons with one track_id in the loaded frames of one sequence (hmr run links
// them, hmr/scene/track.h).
struct TrackInfo {
  std::string sequence;
  int id = -1;
  std::vector<PersonKey> persons;  // in frame order
  double mean_points = 0, mean_score = 0;
  int edited = 0, keyframes = 0, propagated = 0, deleted = 0;
  bool shape_locked = false;  // every person's
};

// Track > Smooth's work between its steps (Session::prepareSmoothing, refineSmoothing,
// Session::applySmoothing): the track as the engine's track stage sees it, one row per frame
// from its first to its last, and the points of the frames it may change.
struct TrackSmoothing {
  int track_id = -1;
  std::size_t first = 0;            // the document frame of row 0
  std::vector<FrameResult> frames;  // one person each where the track has a body
  std::vector<Track> tracks;        // the one track
  std::vector<PersonKey> changed;   // the persons it may change (no corrections)
  std::vector<BodyParams> shown;    // their bodies when prepared (later edits win)
  TrackOptions options;
  TrackPoints points;
  std::size_t bodies = 0;  // the track's bodies
  bool cancelled = false;
};
// The refinement itself, fits included (any thread; `control` reports "fits" and cancels).
void refineSmoothing(TrackSmoothing& smoothing, const BodyModel& model, const Control& control);

// What changed, for the window: a person's state (body, keypoints, existence) or the history.
struct SessionChange {
  PersonKey key;
  bool body = false;  // a refit result was applied (key's body changed)
  bool drag = false;  // ... by a drag refit
  double refit_seconds = 0;
};

class Session {
 public:
  explicit Session(std::shared_ptr<Document> document);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  Document& document() { return *doc_; }
  const Document& document() const { return *doc_; }

  // Selection: the frame shown and the selected person's id (-1 none).
  std::size_t frame() const { return frame_; }
  int selected() const { return selected_; }
  void setFrame(std::size_t frame);
  void select(int id);

  // The person (frame, id), or nullptr; index() its position in the frame (-1 none).
  const StudioPerson* person(const PersonKey& key) const;
  int index(const PersonKey& key) const;

  // Edits (each one undo step; false when there is nothing to do).
  bool moveJoint(const PersonKey& key, int joint, const Eigen::Vector3d& position);
  bool resetJoint(const PersonKey& key, int joint);
  bool resetAllJoints(const PersonKey& key);
  bool refit(const PersonKey& key);  // Edit > Refit: the final refit of the corrections as they are
  bool deletePerson(const PersonKey& key);
  bool addPerson(std::size_t frame, StudioPerson person);  // appended; its id must be new
  // A drag of one joint: one edit from beginDrag() to endDrag() (cancelDrag(): no edit).
  bool beginDrag(const PersonKey& key, int joint);
  void dragTo(const Eigen::Vector3d& position);
  void endDrag();
  void cancelDrag();
  bool dragging() const { return drag_.has_value(); }
  std::optional<PersonKey> dragKey() const;

  // Tracks (each edit one undo step; its persons refitted; false or 0 when nothing changes).
  // Edits that reach other frames change only loaded frames: the window loads them first.
  std::vector<TrackInfo> tracks() const;
  std::optional<TrackInfo> track(const PersonKey& key) const;  // the track of `key`'s person
  // Carries the corrections of `key` to its track's persons in the next `count` frames
  // (count < 0: the preceding ones; frames the track missed count too): each user-set keypoint
  // as its displacement from the reference body's joint, in the body's root frame (the global
  // orientation), added to each frame's own reference joint, so the frames keep the motion
  // the engine saw and take the correction; those frames' other corrections stay. The frames
  // changed are marked propagated from key.frame. Returns how many persons changed.
  int propagate(const PersonKey& key, int count);
  bool setKeyframe(const PersonKey& key, bool on);
  // Between each two consecutive keyframes of key's track: the frames' corrections are the
  // interpolated body's joints (rotations slerped in pose space, hmr/scene/track_export.h)
  // for the joints either keyframe corrected; each frame refitted to its points. Returns how
  // many persons changed.
  int interpolateKeyframes(const PersonKey& key);
  // `from`'s persons join `into` (same sequence); refused (false, `error` says why) when both
  // have a person in one frame.
  bool mergeTracks(const PersonKey& into, const PersonKey& from, std::string* error = nullptr);
  // key's person and the later ones of its track become a new track; returns its id (-1: none).
  int splitTrack(const PersonKey& key);
  int deleteTrack(const PersonKey& key);  // every person of the track deleted
  // Every person of key's track takes key's betas and keeps them in refits (shape_locked;
  // undo unlocks).
  int lockShape(const PersonKey& key);
  // The track's bodies refined over time as hmr run --temporal does (hmr/scene/track.h: the
  // joints and meshes smoothed along the track, MeshIK per frame, then each body fitted to its
  // points; a locked shape stays), from the bodies shown now. Persons with corrections count as
  // the most trusted frames and keep their bodies; the others take the refined body (their
  // reference too, so a later correction refits from it). One undo step; returns how many
  // persons changed (0 with fewer than 3 bodies in the track).
  int smoothTrack(const PersonKey& key);
  // The same in steps, so that the window runs the fits on a worker: prepare (none when the
  // track has fewer than 3 bodies or nothing to change), refineSmoothing (above), apply (one
  // undo step; persons edited, deleted or gone since prepare keep their state). Owner's thread.
  std::optional<TrackSmoothing> prepareSmoothing(const PersonKey& key) const;
  int applySmoothing(const TrackSmoothing& smoothing);

  // The track's motion as the loaded frames show it now (corrections included; deleted
  // persons left out), for writeTrackMotionFiles (hmr/scene/track_export.h).
  TrackMotion trackMotion(const TrackInfo& track, double framerate = 10) const;

  bool canUndo() const { return done_ > 0; }
  bool canRedo() const { return done_ < history_.size(); }
  std::string undoText() const;
  std::string redoText() const;
  bool undo();
  bool redo();
  const std::vector<Edit>& history() const { return history_; }
  std::size_t historyPosition() const { return done_; }

  // Unsaved state: the history moved since the last save, or the document was restored from a
  // recovery file (unsaved until saved or discarded).
  bool modified() const;
  void markSaved();     // after a save: the current position is clean
  void markRestored();  // after opening a recovery file: unsaved
  void reset();         // after opening: empty history, nothing pending, clean

  // Refits.
  void pump();                    // applies finished refits (owner's thread)
  bool refitsPending() const;     // queued or running
  void waitIdle();                // waits for every queued refit and applies it (tests, saves)
  std::function<void()> on_work;  // from the worker: a result waits for pump()
  // Called after every change the window should show (owner's thread).
  std::function<void(const SessionChange&)> on_change;
  int refitsApplied() const { return applied_; }

 private:
  struct Job {
    PersonKey key;
    StudioPerson input;
    RefitMode mode = RefitMode::kFinal;
    std::uint64_t serial = 0;
    std::shared_ptr<CancelToken> cancel;
  };
  struct Done {
    Job job;
    std::optional<PersonResult> result;
    std::string error;
  };
  StudioPerson* mutablePerson(const PersonKey& key);
  void push(Edit edit);
  // One edit of many persons: `change` applied to each of `keys` (stamped); those whose
  // `refit` is set are refitted. Returns how many persons it changed.
  int editMany(std::string text, const std::vector<PersonKey>& keys, bool refit,
               const std::function<void(const PersonKey&, StudioPerson&)>& change);
  // One edit of `p` (the person `key`): `change` applied, stamped, one undo step; `refit` marks
  // the body pending and queues its final refit.
  void edit(const PersonKey& key, StudioPerson& p, std::string text, bool refit,
            const std::function<void(StudioPerson&)>& change);
  void apply(const PersonKey& key, const std::optional<StudioPerson>& state, bool insert);
  void queueRefit(const PersonKey& key, RefitMode mode);
  void notify(const SessionChange& change);
  void work();

  std::shared_ptr<Document> doc_;
  std::size_t frame_ = 0;
  int selected_ = -1;
  std::vector<Edit> history_;
  std::size_t done_ = 0;                  // edits applied: history_[0, done_)
  std::optional<std::size_t> clean_ = 0;  // the saved position (none: never clean)
  struct Drag {
    PersonKey key;
    int joint = -1;
    StudioPerson before;
  };
  std::optional<Drag> drag_;
  int applied_ = 0;

  // Worker state (guarded by mutex_).
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<Job> queue_;
  std::optional<Job> running_;
  std::vector<Done> finished_;
  std::uint64_t serial_ = 0;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace hmr::studio
