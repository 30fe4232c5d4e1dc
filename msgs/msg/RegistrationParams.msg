# Parameters of a bidirectional TPS-RPM registration (paper section 9.2); mirrors RpmParams
# of the lfd registration node.
#
# The last field, `setting`, selects a preset:
#   "transfer" - the setting for trajectory transfer (unit-box scaling, 50 iterations,
#                lambda 10 -> 0.1, rot_reg (1e-4, 1e-4, 0.1), Gaussian kernel);
#   "rope_transfer" - "transfer", but when both clouds lie as one open curve (no crossing)
#                the forward map is fit to correspondences equally spaced in arc length along
#                the two ropes (a rope is inextensible); the inverse and the cost stay TPS-RPM's;
#   "cost"     - the setting used to rank demonstrations (20 iterations, lambda 10 -> 1,
#                Gaussian kernel, voxel 0.015 m);
#   ""         - no preset: every field is used exactly as given (so all of them must be
#                valid: n_iter >= 1, reg_* > 0, rad_* > 0, ...).
# When `setting` is non-empty, a field left at 0 (numbers), "" (strings) or false
# (exact_final_fit) means "use the setting's default"; rot_reg counts as unset only when all
# three entries are 0. Any other value overrides the preset. (So with a preset, exact_final_fit can only be switched
# on, and voxel can not be switched off; use setting "" for that.)

# Number of annealing iterations.
uint32 n_iter
# Regularization lambda at the first iteration.
float64 reg_init
# Regularization lambda at the last iteration.
float64 reg_final
# Correspondence radius sigma at the first iteration (scaled frame).
float64 rad_init
# Correspondence radius sigma at the last iteration (scaled frame).
float64 rad_final
# Diagonal D of the affine regularizer tr((B-I)^T D (B-I)), per input axis.
float64[3] rot_reg
# Weight of the outlier row and column before balancing.
float64 outlier_prior
# Mass of the outlier row and column, as a fraction of the number of points.
float64 outlier_frac
# Sinkhorn iterations per correspondence update.
uint32 sinkhorn_iters
# Scaling of the clouds before fitting: "none" or "unit_box".
string scaling
# Distance kernel of the correspondences: "gaussian" (paper eq. 19) or "laplacian".
string kernel
# Make the last iteration an exact weighted fit (O(n^3)) instead of a majorization step.
bool exact_final_fit
# Voxel-grid downsample both clouds to this edge length (metres) before registering;
# 0 = use the clouds as given (with setting "", or the preset's value otherwise).
float64 voxel

# The preset: "transfer", "cost" or "" (see the top of this file).
string setting
