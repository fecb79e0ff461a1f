# Eigenvalues of the continuous model against the equivalent s = ln(z) / (M T_s) of the sampled
# drive (obstab pmsm sampled poles, docs/sampled.md), upper half-plane. Data: the continuous CSV
# (speed_pu, branch, re, im: obstab pmsm poles) and the sampled CSV (speed_pu, ..., s_re, s_im).
# The window is that of the continuous eigenvalues with a margin: the sampled drive's own fast
# eigenvalues (current control, filters, delay) lie far to the left, outside it.
# Extra variables: file (continuous), sampled_file, title_text.
load "common.gp"
if (!exists("title_text")) title_text = "Continuous and sampled eigenvalues"
set title title_text
set xlabel "Re(s) (rad/s)"
set ylabel "Im(s) (rad/s)"
stats data(file) using "re" nooutput
xlo = STATS_min < 0 ? STATS_min : 0
xhi = STATS_max > 0 ? STATS_max : 0
stats data(file) using "im" nooutput
yhi = STATS_max > 0 ? STATS_max : 1
set xrange [xlo - 0.25 * (xhi - xlo) : xhi + 0.1 * (xhi - xlo)]
set yrange [0 : 1.15 * yhi]
set cblabel "operating-point speed {/Symbol w}_{m0} (p.u.)"
set palette defined (0 "#2166ac", 0.25 "#67a9cf", 0.5 "#333333", 0.75 "#ef8a62", 1 "#b2182b")
set cbrange [-1:1]
set key top left
set yzeroaxis lt 1 dt 2 lc rgb "black"
plot data(file) using "re":"im":"speed_pu" with points pt 7 ps 0.5 palette title "continuous model", \
     data(sampled_file) using "s_re":"s_im":"speed_pu" with points pt 6 ps 1.0 lw 1.2 palette title "sampled drive, s = ln(z) / (M T_s)"
