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

// Every track of every sequence in `results_dir` (hmr::InputError naming the file when
// tracks.json or a frame result is missing or does not hold the track's person).
std::vector<TrackMotion> readTrackMotions(const std::filesystem::path& results_dir,
                                          double framerate = 10);

// The files described above, written atomically.
void writeAmassNpz(const std::filesystem::path& path, const TrackMotion& motion);
std::string trackBvh(const TrackMotion& motion, const BodyModel& model);
void writeTrackBvh(const std::filesystem::path& path, const TrackMotion& motion,
                   const BodyModel& model);

}  // namespace hmr
