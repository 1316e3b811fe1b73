#!/usr/bin/env bash
# Regenerates the images in screenshots/ from the built project, headless (`hmr render`: no X
# server, no Xvfb; DISPLAY may be unset).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
hmr="$root/build/bin/hmr"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
render() { "$hmr" render --view meshes --quiet "$@"; }

"$hmr" demo --out "$out" --engine smplify-cloud > /dev/null  # the captions say points-only fits
(cd "$out" && render rest.obj walk.obj sit.obj phone.obj beta0_minus2.obj beta0_plus2.obj beta1_minus2.obj beta1_plus2.obj \
   --cell 360 --out "$root/screenshots/openbody_poses_shapes.png")
(cd "$out" && render crop_points.ply+crop_truth.obj crop_points.ply+crop_fit.obj --zup --cell 420 \
   --out "$root/screenshots/fit_demo.png")
(cd "$out" && render level0.obj level2.obj level4.obj level6.obj level8.obj level9.obj --edges --cell 360 \
   --out "$root/screenshots/openbody_hierarchy.png")

# Person crops (HDL-64E) at 8 m and 25 m, and behind occluders: returns over the true mesh.
"$hmr" synth persons --count 20 --distance 8:8.01 --occluders 0 --seed 11 --out "$out/p8" --quiet > /dev/null
"$hmr" synth persons --count 20 --distance 25:25.01 --occluders 0 --seed 11 --out "$out/p25" --quiet > /dev/null
"$hmr" synth persons --count 40 --distance 10:15 --occluders 1 --seed 12 --out "$out/pocc" --quiet > /dev/null
cols=()
for spec in p8:0 p8:2 p25:0 p25:2 pocc:1 pocc:3; do
  set="${spec%%:*}" i="${spec##*:}"
  "$hmr" synth export --dataset "$out/$set" --index "$i" --out "$out/${set}_$i" > /dev/null
  cols+=("$out/${set}_${i}_points.ply+$out/${set}_${i}_mesh.obj")
done
render "${cols[@]}" --zup --cell 330 --out "$root/screenshots/synthetic_person_crops.png"

# A full HDL-64E frame: five people (coloured) along a generated street.
"$hmr" synth scene --persons 5 --frames 1 --seed 2 --out "$out/synth" --quiet > /dev/null
# (hmr render runs the engine on the frame: its caption counts the engine's detections.)
"$hmr" render "$out/synth/frame_000000.pcd" --view scene --camera top --colour segment --no-meshes \
  --size 1400x700 --point-size 2 --heading-starts 1 --quiet --out "$root/screenshots/synthetic_scene.png"
# The scene demo: four people found in frame 0; their points over the reconstruction and over
# the true body, side by side.
(cd "$out" && render scene_person0_points.ply+scene_person0_fit.obj scene_person0_points.ply+scene_person0_truth.obj \
   scene_person1_points.ply+scene_person1_fit.obj scene_person1_points.ply+scene_person1_truth.obj \
   scene_person2_points.ply+scene_person2_fit.obj scene_person2_points.ply+scene_person2_truth.obj \
   scene_person3_points.ply+scene_person3_fit.obj scene_person3_points.ply+scene_person3_truth.obj \
   --zup --cell 300 --out "$root/screenshots/scene_demo_people.png")
# hmr render's own views on the demo's frame 0 and its results (hmr demo ran the engine).
"$hmr" render "$out/scene/frame_000000.pcd" --results "$out/results" --view scene --size 1600x900 \
  --quiet --out "$root/screenshots/render_scene.png"
"$hmr" render "$out/scene/frame_000000.pcd" --results "$out/results" --view sheet --size 1920x1080 \
  --quiet --out "$root/screenshots/render_sheet.png"
"$hmr" render "$out/scene/frame_000000.pcd" --results "$out/results" --view person --quiet \
  --out "$root/screenshots/render_person.png"
# The studio's real window (Qt needs an X server: Xvfb here, when xvfb-run is installed), on
# the demo's scene and results, one person selected: scene, front/side views with MPERE colours,
# the person table.
if command -v xvfb-run > /dev/null && [ -x "$root/build/bin/hmr-studio" ]; then
  studio() { xvfb-run -a -s "-screen 0 1400x900x24" "$root/build/bin/hmr-studio" --restore no \
      --recovery "$out/recovery.json" "$@" > /dev/null; }
  "$hmr" synth scene --persons 8 --frames 1 --seed 31 --out "$out/s8" --quiet > /dev/null
  "$hmr" run "$out/s8" --out "$out/s8r" --quiet > /dev/null
  studio "$out/s8" --results "$out/s8r" --person 4 --screenshot "$root/screenshots/studio_person.png"
  "$hmr" synth scene --persons 8 --frames 6 --seed 41 --out "$out/s6" --quiet > /dev/null
  "$hmr" run "$out/s6" --out "$out/s6r" --quiet > /dev/null
  studio "$out/s6" --results "$out/s6r" --person 3 --show failures --screenshot "$root/screenshots/studio_failures.png"
  "$hmr" synth scene --persons 6 --frames 25 --seed 9201 --crossings 1 --groups 1 --idle-motion \
    --out "$out/seq" --quiet > /dev/null
  "$hmr" run "$out/seq" --out "$out/seqr" --quiet > /dev/null
  studio "$out/seq" --results "$out/seqr" --person 3 --show tracks --screenshot "$root/screenshots/studio_tracks.png"
fi
echo "wrote screenshots/*.png"
