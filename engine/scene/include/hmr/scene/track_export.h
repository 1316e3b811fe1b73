#pragma once
// A track's motion for other tools (hmr export-tracks): read from a results folder of hmr run
// (tracks.json and the frame results), written as
//  - an npz in the AMASS layout: poses (T, 72) f8 (global orientation then the 23 body joints,
//    axis-angle), betas (B,) f8, trans (T, 3) f8, mocap_framerate () f8, gender () '<U7'
//    ("neutral"), as numpy.load reads it; in the results' coordinates (metres, z up);
//  - a BVH of the track's skeleton: the body model's 24 joints with their rest offsets for the
//    track's betas (metres), the root with Xposition Yposition Zposition Zrotation Yrotation
//    Xrotation, every other joint Zrotation Yrotation Xrotation (degrees); the root position
//    is the pelvis.
// Frames a track missed between two it has are filled in (rotations slerped, translations
// interpolated), so both files hold one row per frame from the track's first to its last.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "hmr/body/body_model.h"

namespace hmr {

struct TrackMotion {
  std::string sequence;
  int track_id = 0;
  std::vector<std::string> frames;  // frame ids, first to last (filled-in ones included)
  std::vector<bool> observed;       // per frame: false where it was filled in
  std::vector<BodyParams> bodies;   // per frame
  Eigen::VectorXd betas;            // the track's shape (the median of its frames' betas)
  double framerate = 10;
};

// The body a fraction `s` of the way from `a` to `b`: each joint's rotation slerped, the
// translation and the betas interpolated linearly.
BodyParams interpolateBody(const BodyParams& a, const BodyParams& b, double s);

// A track's motion from the frames it was seen in: `seen` holds (position in `frame_ids`, body)
// in time order; the frames between two of them are filled in. Empty `betas`: the median of the
// seen bodies' betas.
TrackMotion trackMotion(std::string sequence, int track_id,
                        const std::vector<std::pair<std::size_t, BodyParams>>& seen,
                        const std::vector<std::string>& frame_ids, Eigen::VectorXd betas,
                        double framerate);

// Every track of every sequence in `results_dir` (hmr::InputError naming the file when
// tracks.json or a frame result is missing or does not hold the track's person).
std::vector<TrackMotion> readTrackMotions(const std::filesystem::path& results_dir,
                                          double framerate = 10);

// The files described above, written atomically.
void writeAmassNpz(const std::filesystem::path& path, const TrackMotion& motion);
std::string trackBvh(const TrackMotion& motion, const BodyModel& model);
void writeTrackBvh(const std::filesystem::path& path, const TrackMotion& motion,
                   const BodyModel& model);
// Both files of a track in `dir`: <sequence with '/' as '_'>_track_<id>.npz and .bvh (no
// sequence: track_<id>); returns the path without the extension.
std::filesystem::path writeTrackMotionFiles(const std::filesystem::path& dir,
                                            const TrackMotion& motion, const BodyModel& model);

}  // namespace hmr
