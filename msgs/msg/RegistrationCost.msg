# The costs of a bidirectional registration (paper section 4, eq. 12).

# The ranking cost (smaller = more similar scenes).
float64 total
# sum_n w_n |f(x_n) - y^_n|^2 / sum_n w_n, metres^2.
float64 forward_residual
# sum_m w_m |g(y_m) - x^_m|^2 / sum_m w_m, metres^2.
float64 inverse_residual
# Bending energy of the forward map f (scaled frame).
float64 forward_bending
# Bending energy of the inverse map g (scaled frame).
float64 inverse_bending
# Fraction of the source mass matched to the outlier column.
float64 source_unmatched
# Fraction of the target mass matched to the outlier row.
float64 target_unmatched
