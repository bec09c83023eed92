# generator_node parameters (src/nodes/generator_node.cpp). Request fields left at 0 use these.
#
# model: the model directory (model.yaml + weights.pt), loaded once at start-up; the node exits
#        with the path in the message when it is missing. launch/generator.launch sets it.
threads: 1                 # torch / OpenBLAS threads; more than the free cores is much slower
num_grasps: 100            # grasps returned (and sampled per round)
sampling_steps: 10         # DDIM steps; >= the model's diffusion steps means full DDPM
sampling_rounds: 2         # independent rounds of num_grasps samples merged before ranking: the
                           # best 100 of 200 by confidence meet the accuracy target, one round's
                           # accuracy does not (docs/model.md); 1 halves the time
temperature: 0.5           # initial-noise scale of DDIM: < 1 = fewer, sharper modes (docs/model.md)
use_critic: true           # confidence from the model's local critic (critic.pt) when it has one
refine_steps: 0            # critic-gradient pose refinement steps per grasp (0 = off)
critic_perturbations: 0    # > 0: confidence = mean critic score of the grasp and this many copies
                           # moved about its TCP (sigma 2 mm, 3 deg per axis); ~12 ms per 100
                           # grasps per copy on one core (docs/model.md)
reference_forward: false   # true: the model's libtorch forward, one call per round (the
                           # benchmarks' baseline, docs/model.md); false: the fused forward
confidence_threshold: 0.0  # drop grasps below this confidence (0 keeps all)
camera_frame: camera_depth_optical_frame  # the cloud's viewpoint, for a critic with view features
                           # (looked up in tf at the cloud's stamp; unknown = scored without it)
# gripper: panda           # default: the model's gripper; another one re-targets (TCP kept)
tf_timeout: 0.5            # s, waiting for target_frame / scene transforms
point_radius: 0.003        # m, each scene-cloud point is a ball of this radius (filter_collisions)
check_approach: false      # filter_collisions also checks the 5 cm approach path
marker_line_width: 0.002   # m, LINE_LIST width of the gripper markers
# Request limits: a request beyond one is refused with the limit named (bounds what one client
# can make the node do; raise them on purpose, e.g. max_sampling_steps 1000 for full DDPM).
max_grasps: 1000           # num_grasps
max_sampling_rounds: 16    # sampling_rounds
max_sampling_steps: 100    # sampling_steps (the default sampler takes 10)
max_cloud_points: 1000000  # width x height of a request's cloud
max_point_range: 100.0     # m, a finite point farther from the frame's origin refuses the cloud
time_budget: 10.0          # s per request, checked before each batch of sampling rounds
busy_timeout: 5.0          # s a request waits while another one generates, then "busy"
service_threads: 4         # threads answering ~generate_grasps (one generates at a time)
