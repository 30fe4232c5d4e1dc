# A fitted thin-plate-spline map f: R^3 -> R^3 (paper eq. 15-16), from the source cloud's
# points to the target cloud's points:
#
#   x~ = input_scale * (x - input_offset)                    (scaled input)
#   y~ = sum_i weights[i] * K(|x~ - centres[i]|) + B x~ + translation
#   y  = y~ / output_scale + output_offset                   (unscaled output)
#
# with the 3-D TPS kernel K(r) = -r and B the 3x3 matrix in `linear`. The weights satisfy the
# side conditions sum_i weights[i] = 0 and sum_i weights[i] centres[i]^T = 0 (eq. 17).
# The default value is the identity map: no centres, linear = I, translation 0, offsets 0,
# scales 1.

# Kernel centres c_i, in the scaled input frame (usually the downsampled source points).
geometry_msgs/Point[] centres
# Kernel weights a_i, one per centre (scaled output frame).
geometry_msgs/Vector3[] weights
# The linear part B, row-major: linear[3*r + c] = B[r][c].
float64[9] linear [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
# The translation c (scaled output frame).
geometry_msgs/Vector3 translation
# o_in: subtracted from an input point before scaling (metres, frame_id).
geometry_msgs/Vector3 input_offset
# s_in: the input scale factor (1 = no scaling).
float64 input_scale 1.0
# o_out: added to the unscaled output (metres, frame_id).
geometry_msgs/Vector3 output_offset
# s_out: the output scale factor (1 = no scaling).
float64 output_scale 1.0
# The frame of both clouds (and of the map's input and output points).
string frame_id
