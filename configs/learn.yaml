# torchdoor learner settings: one set for every task and every arm, as in the paper (what is an
# arm's own, its damping, speed guard and armature, lives in its robot file: configs/robots/).
# Paper values (Sec. IV) are marked "paper"; the rest are unstated there and chosen here.
# Any key can be overridden on the command line: --set learner.sigma2=30 --set controller.v_d=0.15
learner:
  rollouts: 20          # paper: 20 roll-outs per experiment
  sigma2: 50.0          # paper: initial exploration variance 50 (taken as N^2)
  sigma2_torque: 0.09   # (N m)^2, the torque dimensions of tasks that learn torques (0.3 N m std)
  decay: 0.97           # paper: alpha
  decay_from: found     # the noise decays from an experiment's first success on; "start" = the paper
  grow: 1.15            # until an experiment's first success its variance grows 15 % per roll-out...
  grow_max: 4.0         # ...up to 4x sigma2: a search that finds nothing widens (1 = off)
  restart: widened      # at an experiment's first success its decay starts at the width that found it ("sigma2": at sigma2)
  noise: weights        # one draw per kernel and roll-out (smooth); "time" = per learning sample
  streams: per_experiment  # a noise generator per experiment, seeded by (seed, e): experiment e of seed s is the same whatever runs beside it; "shared" = one for all (the release before)
  h: 10.0               # PI^2 eliteness (dimensionless)
  update: per_step      # PI^2 with cost-to-go; "episodic" = PI^BB
  time_weighting: true
  encode: aligned       # see torchdoor/learner.py; "time" = the paper's fit on the time phase
  ridge: 0.3            # of the aligned fit of the controller's share: 1.0 kept 67 % of a 0.9 s unlatching push, 0.3 keeps 82 %
  prior_shrink: 0.5     # until a roll-out succeeds, pull the policy 50 % back toward zero per update (0.15 before)
  prior_shrink_torque: 0.5  # the same, 50 %, for the torque dimensions of tasks that learn torques (knobs)
  phase_weights: cost   # weights of stored roll-outs in (22): "cost" = 1/c_t (paper), "pi2" = their PI² probabilities
  sampler_size: 10      # importance sampler length L
  greedy_every: 1       # paper: 5; 1 evaluates after every roll-out ("roll-outs to learn")
  elitist: true         # an update replaces a policy that works only if it works too
  greedy_elite: true    # a failed greedy roll-out is followed by the best successful stored one, replayed greedily
  elite_clock: true     # ...and that replay follows the stored roll-out's phase in time, not at the replay's distance (false = before)
  refine_with_controller: true  # once a policy works, keep exploring with the controller (false: the policy and its noise alone)
  refine_accept: works  # what replaces a working policy: one that works too ("cheaper": that works at no higher cost)
  refine: shrink        # a working policy's next candidate: itself, its wrench scaled by refine_shrink ("pi2": the PI² update, the release before)
  refine_shrink: 0.85   # the first factor of "shrink": squared after an accepted try (at least 0.5), its square root after a refused one
  refine_max_time: 4.0  # s: "shrink" keeps only candidates that open within this time (0 = within the episode)
  library: none         # a policy library to start from: none (the paper's method), default, default:<robot> or a folder
  library_tries: 2      # first exploration roll-outs that play library entries while nothing opened (each counts)
  library_noise: true   # a library roll-out plays its entry plus the roll-out's exploration noise (false: the entry alone)
  library_order: general  # tries: the entries that opened most of the library's own mechanisms first ("cover": a greedy cover)
  library_pick: sample   # the entry a try plays: drawn per experiment by how much of the library it opened ("first": the next in rank order)
  library_failed: keep  # a library try that did not open is learned from, as any roll-out ("discard": dropped from the sampler)
controller:
  kp: 50.0              # paper: Kp = 50 I  (N per m/s)
  ko: 0.5               # paper: Ko = 50 I; here the torque law (11) of tasks that learn torques, see README
  v_d: 0.2              # desired tool speed, m/s
  omega_d: 1.0          # desired angular speed, rad/s (torque tasks only)
  lam: 100.0            # direction filter (5) bandwidth, 1/m
  lam_o: 10.0           # direction filter (10) bandwidth, 1/rad
  max_force: 40.0       # N
  max_torque: 5.0       # N m
  v_on: 0.01            # "moving" once faster than this for n_on outer steps (m/s); 0.02 before
  v_off: 0.005          # "stopped" once slower than this for n_off outer steps (m/s); 0.01 before
  n_on: 2
  n_off: 2
  gamma_on: 0.1         # m/rad of angular speed in the moving test, where the controller applies torques
  power_gate: true      # only motions along the applied force count as moving
  ki: 150.0             # N/m: integral term of (6) while moving: the arm's damping cannot hold a motion far below v_d (0 = the paper)
  force_on_translation: true  # with torques: (6) pushes only while the tool translates (a knob turned in place is no translation)
  null_stiffness: 5.0   # posture keeping (12), N m/rad
  null_damping: 0.5
  limit_gain: 0.0       # joint-limit avoidance, N m at a fault threshold (0 = off, the paper)
  limit_margin: 0.3     # rad inside the thresholds where it acts
  limit_space: nullspace  # nullspace: under the tool's wrench (12); joint: the wrench yields near a limit
  torques: false        # the paper's tasks needed forces only
policy:
  n_kernels: 10
  alpha_s: 3.0          # canonical system (18): s(T) = exp(-3)
  width_factor: 1.0
  scale_by_phase: false # eq. (15) multiplies by s, the fit (21) does not
  gamma: 0.1            # weight of angular distance in nu (22), m/rad
  max_phase_lag: 1.25   # the phase advances at least at 0.8x and at most at 2x the canonical rate
  max_phase_lead: 2.0
  time_speed: 0.01      # distance credited per second (m/s) so nu always grows
  phase_alignment: true # distance-based auxiliary phase (22)
  blend: add            # "switch" = Algorithm 1 as printed
  hold: accumulate      # "none" = Algorithm 1 as printed
  hold_min_travel: 0.01 # m of driven travel before a motion leaves its push behind
  hold_face: no_push_in # a stopped motion leaves behind all of its push but a push into the face ("whole": all; "across": only across it)
  yield_to_motion: true # exploration never pushes against a motion the controller drives (false = the paper)
rollout:
  episode_length: 6.0   # s
  dt: 0.002             # paper: inner loop 0.002 s
  outer_dt: 0.05        # paper: outer loop 0.05 s
  learn_dt: 0.1         # paper: learning signals at 0.1 s
  speed_guard: 0.7      # the inner loop damps joints above 0.7 of their velocity limit (0 = the paper)
  progress: mechanism   # what judges an opening: the mechanism's joint, or arm (the tool's own path, as on a real door)
costs:
  speed_weight: 10.0    # paper: c_i = 10 |v_d - |p_dot||
  fail_weight: 10.0     # paper: 10 (phi_d - phi), here per fraction of the target
  control_weight: 0.001 # R of (13) on the policy share of the wrench, per N^2 s
  force_weight: 0.0     # R_F per N^2 s: an opening's applied force, once its experiment has a working policy (0 = off)
