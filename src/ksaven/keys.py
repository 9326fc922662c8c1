"""Every TensorDict key ksaven reads or writes, spelled once.

Other modules import these constants; nothing else spells a key. Shapes are per environment (the env's
batch dimensions come first).

Privileged keys (:data:`PRIVILEGED`) carry ground truth that only losses, metrics and reference agents may
read; a learned policy must never take one as input.
"""

from __future__ import annotations

# --- TorchRL's own keys (kept here so ksaven code never spells them either) ---
ACTION = "action"
REWARD = "reward"
DONE = "done"
TERMINATED = "terminated"
TRUNCATED = "truncated"
NEXT = "next"
RESET = "_reset"
IS_INIT = "is_init"  # bool [1]: written by TorchRL's InitTracker, True on an episode's first step
LOGITS = "logits"  # float32 [4]: the policy's action logits
STATE_VALUE = "state_value"  # float32 [1]: the critic's value (ClipPPOLoss and GAE read this name)
# What the actor's pass also computes, so the PPO loss runs the shared network once per minibatch:
VALUE_ESTIMATE = "value_estimate"  # float32 [1]: the value head's output in the actor's pass
LOCATION_ESTIMATE = "location_estimate"  # float32 [2]: f_loc's predicted (ahead, left) offset of the goal, metres
DRR_ESTIMATE = "drr_estimate"  # float32 [1]: f_loc's predicted DRR
ACTION_LOG_PROB = "action_log_prob"  # float32 []: log-probability of the sampled action (ClipPPOLoss)
VALUE_TARGET = "value_target"  # float32 [1]: GAE's return estimate (TorchRL's name)
ADVANTAGE = "advantage"  # float32 [1]: GAE's advantage (TorchRL's name)
TEACHER_ACTED = "teacher_acted"  # bool []: stage 0 took the oracle's action at this step, not the student's

# --- observations from sensors ---
POSE = "pose"  # float32 [4]: x, y (metres), heading (radians), t (steps), in the episode-start frame
CATEGORY = "category"  # float32 [21]: one-hot goal category (read by AudioObjectGoal only)
EPISODE_ID = "episode_id"  # int64 [1]: which episode a slot runs (seeds its randomness; not a hint)
RGB = "rgb"  # uint8 [3, 128, 128]
DEPTH = "depth"  # float32 [1, 128, 128], metres / 10, clipped to [0, 1]
AUDIO = "audio"  # float32 [2, 16000]: 1 s of binaural sound at 16 kHz

# --- hearing ---
SPECTROGRAM = "spectrogram"  # float32 [3, 65, 26]: log-mel left, log-mel right, GCC-PHAT
SILENT = "silent"  # bool [1]: the audio is all zeros (read from the waveform; what beliefs hold on)
HEARD_POSE = "heard_pose"  # float32 [4]: the pose of the last step that sounded (HoldLastSound)
HEARD_OFFSET = "heard_offset"  # float32 [5]: that pose seen from now: (ahead, left) m, cos, sin of the turn, steps / 10

# --- perception (classifier scores, beliefs and graph embeddings) ---
VISION_SCORES = "vision_scores"  # float32 [45]: scores of the 21 objects then the 24 regions
AUDIO_SCORES = "audio_scores"  # float32 [21]: scores of the 21 objects
AUDIO_BELIEF = "audio_belief"  # float32 [21]: running average of audio_scores, held while silent
VISION_GEN = "vision_gen"  # float32 [64]: GEN^v graph embedding of vision_scores
AUDIO_GEN = "audio_gen"  # float32 [64]: GEN^b graph embedding of audio_belief

# --- policy state, carried step to step by a primer (detached: no gradient through time) ---
PREV_ACTION = "prev_action"  # int64 []: the action taken before this step (ignored on an episode's first step)
LOCATION_BELIEF = "location_belief"  # float32 [2]: l_t, the sounding object's (ahead, left) belief, metres
PREV_POSE = "prev_pose"  # float32 [4]: the pose the location belief was expressed in
RECURRENT_STATE = "recurrent_state"  # float32 [H]: the seq2seq baselines' GRU state
MEMORY = "memory"  # float16 [S, E]: the SMT's scene memory in stage 2, oldest entry first
MEMORY_MASK = "memory_mask"  # bool [S]: which memory slots hold an entry of this episode

# --- inside the policy: what one part of the step writes for the next (dropped from the policy's output) ---
VISION_FEATURES = "vision_features"  # float32 [128]: f_e^v(rgb-d)
GEN_V_FEATURES = "gen_v_features"  # float32 [64]: GEN^v's output, as the memory entry takes it
AUDIO_FEATURES = "audio_features"  # float32 [64]: f_e^b(spectrogram)
POSE_FEATURES = "pose_features"  # float32 [2]: the pose's (x, y)
ACTION_FEATURES = "action_features"  # float32 [16]: the previous action's embedding
CATEGORY_FEATURES = "category_features"  # float32 [21]: the goal category as the entry takes it
MEMORY_ENTRY = "memory_entry"  # float32 [E]: e_t, this step's memory entry (or the GRU's input)
MEMORY_SLOTS = "memory_slots"  # float32 [S, E]: what the SMT attends over this step
MEMORY_SLOTS_MASK = "memory_slots_mask"  # bool [S]
BELIEF_QUERY = "belief_query"  # float32 [Q]: the SMT decoder's query
STATE_FEATURES = "state_features"  # float32 [D]: the SMT's (or the GRU's) output, which both heads read
POLICY_INTERNAL = (
    VISION_FEATURES,
    GEN_V_FEATURES,
    AUDIO_FEATURES,
    POSE_FEATURES,
    ACTION_FEATURES,
    CATEGORY_FEATURES,
    MEMORY_ENTRY,
    MEMORY_SLOTS,
    MEMORY_SLOTS_MASK,
    BELIEF_QUERY,
    STATE_FEATURES,
)

# --- privileged ground truth (auxiliary losses, metrics, reference agents) ---
GOAL_REL = "goal_rel"  # float32 [2]: goal object centre in the agent frame (forward, left), metres
SOUND_ON = "sound_on"  # bool [1]: the goal is sounding during this observation
DRR = "drr"  # float32 [1]: direct-to-reverberant ratio of the impulse response, 0 while silent
AT_VIEWPOINT = "at_viewpoint"  # bool [1]: the agent stands on a viewpoint of the goal
ORACLE_ACTION = "oracle_action"  # int64 []: next action of the shortest plan behind n*
ORACLE_OPTIMAL = "oracle_optimal"  # bool [4]: every action that begins an optimal plan (oracle_action is one)
OBJECT_LABELS = "object_labels"  # int64 [128, 128]: object category per pixel, -1 where none
REGION_LABELS = "region_labels"  # int64 [128, 128]: region category per pixel, -1 where none

# --- episode metrics, written on the step that ends an episode (zeros otherwise) ---
METRICS = "metrics"
SUCCESS = "success"
SPL = "spl"
SNA = "sna"
DISTANCE_TO_GOAL = "distance_to_goal"
SWS = "sws"
PATH_LENGTH = "path_length"
NUM_ACTIONS = "num_actions"
METRIC_NAMES = (SUCCESS, SPL, SNA, DISTANCE_TO_GOAL, SWS, PATH_LENGTH, NUM_ACTIONS)
METRIC_KEYS = tuple((METRICS, name) for name in METRIC_NAMES)

PRIVILEGED = (GOAL_REL, SOUND_ON, DRR, AT_VIEWPOINT, ORACLE_ACTION, ORACLE_OPTIMAL, OBJECT_LABELS, REGION_LABELS)
