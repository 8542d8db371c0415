#!/bin/sh
# Regenerates the result-document fixtures (see README.md here). Run from the repository
# root with the package importable (PYTHONPATH=src) at the commit the README names.
set -e
S="${STRONGARM:-strongarm}"
D=tests/data/documents
PAY="--task T1 --splines 6 --limits 0.409 0.121 --seed 0 --jobs 1 --no-progress"
RR="--task T1 --splines 6 --limits 50% 75% --seed 0 --jobs 1 --no-progress"
$S solve $RR --starts 10 --samples 21 --out $D/trajectory_rr.json
$S solve $D/planar_obstacle_payload.toml --seed 0 --jobs 1 --no-progress \
    --samples 21 --out $D/trajectory_scene.json
$S solve --task T1 --splines 4 --limits 50% 75% --seed 0 --jobs 1 --no-progress \
    --objective effort --max-duration 1.5 --starts 4 --samples 21 --out $D/trajectory_effort.json
$S solve $RR --starts 4 --payload-range 0.5,1.0 --samples 21 --out $D/trajectory_payload_range.json
$S payload $PAY --starts 4 --samples 21 --out $D/payload.json
$S payload $PAY --starts 4 --samples 21 --durations 1,1.5 --out $D/payload_curve.json
$S payload $PAY --starts 4 --samples 21 --around 0.05 --out $D/payload_interval.json
$S bangbang --task T1 --limits 50% 75% --guesses 8 --jobs 1 --samples 21 \
    --out $D/time_optimal.json
$S bangbang --task T1 --limits 50% 75% --guesses 8 --jobs 1 --samples 21 \
    --objective effort --max-duration 1.5 --out $D/effort_bound.json
$S track $D/trajectory_scene.json --out $D/tracking.json
$S solve --task T1 --splines 4 --limits 15% 15% --seed 0 --jobs 1 --no-progress --starts 2 \
    --samples 21 --time-limit 20 --out $D/trajectory_failed.json || true  # exit 1: no plan
$S solve examples/planar3.toml --sphere 0.3,0.3,0,0.05 --seed 0 --jobs 1 --no-progress \
    --starts 2 --samples 21 --time-limit 20 --out $D/trajectory_urdf_scene.json
$S solve examples/panda_mbm_box.toml --time-limit 10 --seed 0 --jobs 1 --no-progress \
    --samples 21 --out $D/trajectory_anytime.json
$S solve examples/panda_hand_pose.toml --starts 2 --seed 0 --jobs 1 --no-progress \
    --samples 21 --out $D/trajectory_pose.json
# the summaries of the fixtures, as the command line printed them
python $D/summaries.py > $D/summaries.txt
