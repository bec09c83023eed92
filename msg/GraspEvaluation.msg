# Verdict of the evaluator for one grasp.

# false when the grasp itself was rejected (NaN pose, non-orthonormal rotation, width out of the
# gripper's range); the other fields are then meaningless and message says why.
bool valid
string message

# FCL check of the gripper at its pre-grasp opening against the object and the scene.
bool collision_free

# Bullet grasp trial: object still between the fingers at the end of the protocol.
# A colliding grasp counts as a failure without a trial (as in ACRONYM).
bool success
float32 object_motion_during_closing_linear    # m
float32 object_motion_during_closing_angular   # rad
float32 object_motion_during_shaking_linear    # m
float32 object_motion_during_shaking_angular   # rad

# Analytic quality (docs/evaluation.md) from the two finger-pad contacts.
bool antipodal
bool force_closure
float32 epsilon              # Ferrari-Canny, L1 grasp wrench space; 0 without force closure
float32 volume               # volume of the grasp wrench space hull
float32 distance_to_center   # m, centre of mass to the grasp axis
