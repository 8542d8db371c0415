"""Defaults shared by the library and the command line, defined once (SI units).

``strongarm solve`` and :func:`strongarm.solve` (and the spec files' ``[solve]``
section) read these, so a call from Python does what the same command does.
"""

from __future__ import annotations

N_SPLINES = 6  # cubic pieces per joint (paper §3.3: the best trade-off on its tasks)
STARTS = 100  # random starts after the seeded ones
# in a URDF arm's scene, "seeded" starts from collision-free paths instead (one planned per
# start, strongarm.planning.seeds.path_guess): random knots seldom clear clutter, and a
# few paths that go round it differently are what the optimisation needs
SCENE_STARTS = 2  # two ways round, one per core of a 2-core machine
# a request in clutter is answered within this (s) unless it says otherwise: the first
# certified plan (path-timed, strongarm.planning.anytime) usually comes within a second;
# then the NLP (IMPROVE): "auto", one start from that plan in the time left; True, the
# starts from further paths as well; False, none (it runs anyway when no path certified)
SCENE_TIME_LIMIT = 10.0
IMPROVE = "auto"
# fraction of every torque limit kept free for feedback (strongarm solve --reserve, spec
# [solve] reserve in %, Request(reserve=)): the plan is certified within the rest
RESERVE = 0.0
SEED = 0
JOBS = None  # worker processes: None, the cores this process may use
INIT = "seeded"  # see strongarm.planning.seeds; "random" is the paper's protocol (§3.2.3)
SOLVER = "sqp"
OBJECTIVE = "time"
TIME_WEIGHT = 1.0  # weighted objective: time_weight * T + energy_weight * E
ENERGY_WEIGHT = 1.0
MAX_DURATION = 60.0  # s, upper bound on T
EFFORT_HORIZON = 5.0  # s, upper bound on T for the effort objective
SAMPLES = 201  # samples of a trajectory in its JSON form
# direct-transcription guesses of the baselines (strongarm bangbang), which a request of
# STARTS random starts or more also gets for its seeds (strongarm.planning.budget)
TIME_OPTIMAL_GUESSES = 64  # 8 miss the best minima of T2 and T4
BOUND_GUESSES = 32  # the minimum-effort bound's
BOUND_SEARCH_STEP = 0.01  # s: RK4 step of the bound's guesses (the best re-solved at 2.5 ms)
INTERVALS = 100  # grid of the baselines' direct transcription (strongarm bangbang --intervals)

# the payload questions (strongarm payload; strongarm.questions.payload)
PAYLOAD_STARTS = 16  # random starts (nlp: of the unloaded problem and the payload NLP)
PAYLOAD_METHOD = None  # None: "path" for a URDF arm in a scene, else "nlp"
RESOLUTION = 0.01  # relative resolution of a bisection (1 %)
MAX_MASS = 100.0  # kg, the search cap

# collision-free paths (strongarm.paths.path)
PATH_TIME_LIMIT = 10.0  # s the planner may search (simplification and repairs: their own)
PATH_RESOLUTION = 0.05  # rad (L2 over the joints) between the postures checked on a motion
PATH_PADDING = 0.005  # m of extra clearance asked of checked postures away from the ends
PATH_PLANNER = "RRT-Connect"

# What a reader refuses before any work (issue 36; strongarm.files.validate applies them),
# so that no input file can hang the machine or exhaust its memory:
MAX_INPUT_BYTES = 20_000_000  # a spec (TOML) or MoveIt (YAML) file: 20 MB
# a result file (JSON): what strongarm solve itself writes at its largest (--samples
# 100,001 of a 7-joint arm is about 70 MB) with room to spare
MAX_RESULT_BYTES = 200_000_000
MAX_DOCUMENT_NODES = 1_000_000  # values (numbers, strings, lists, tables) in a spec or MoveIt
# file; a scene of MAX_SCENE_OBJECTS boxes has about 400,000
MAX_DOCUMENT_DEPTH = 64  # nesting of lists and tables in any input document
MAX_SCENE_OBJECTS = 10_000  # obstacles of one scene (a MoveIt scene's primitives included)
MAX_LENGTH_M = 1e6  # m: a coordinate, size or distance of a scene, a pose or a line
MAX_PAYLOAD_KG = 1e4  # kg: beyond the heaviest industrial arm's rating (2.3 t), times four
MAX_JOINT_STATE = 1e6  # rad or m, per s, per s^2: a task's positions, velocities, accelerations
