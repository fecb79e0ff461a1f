# Pole loci of the PMSM closed loops (38) / (39) against the operating-point speed (paper 001,
# Fig. 5). Data: CSV speed_pu,branch,re,im (obstab pmsm poles). Only the upper half-plane is
# shown, as in the paper (the loci are symmetric about the real axis). Eigenvalues with
# Re(s) > 1e-6 1/s are ringed in black ("unstable"), so a small excursion into the right
# half-plane is visible even at a scale where it is a fraction of a pixel.
# Extra variables: file (data file name), title_text, xrange / yrange (gnuplot ranges in rad/s,
# e.g. "[-120:20]"), cbmax (speed colour range +-cbmax, p.u.).
load "common.gp"
if (!exists("title_text")) title_text = "Eigenvalues against speed"
set title title_text
set xlabel "Re(s) (rad/s)"
set ylabel "Im(s) (rad/s)"
if (exists("xrange")) {
  eval "set xrange ".xrange
} else {
  # the data with a margin on both sides, always including the imaginary axis
  stats data(file) using "re" nooutput
  xhi = STATS_max > 0 ? STATS_max : 0
  xlo = STATS_min < 0 ? STATS_min : 0
  set offsets 0.03 * (xhi - xlo), 0.03 * (xhi - xlo), 0, 0
}
if (exists("yrange")) { eval "set yrange ".yrange } else { set yrange [0:*] }
set cblabel "operating-point speed {/Symbol w}_{m0} (p.u.)"
# diverging: blue (negative speed), dark grey (zero), orange-red (positive); no light colour near
# zero speed, where the low-speed instability is
set palette defined (0 "#2166ac", 0.25 "#67a9cf", 0.5 "#333333", 0.75 "#ef8a62", 1 "#b2182b")
if (exists("cbmax")) { eval "set cbrange [-".cbmax.":".cbmax."]" } else { set cbrange [-1:1] }
set key top left
set yzeroaxis lt 1 dt 2 lc rgb "black"
unstable(re, im) = re > 1e-6 ? im : 1/0
plot data(file) using "re":"im":"speed_pu" with points pt 7 ps 0.45 palette title "eigenvalue (colour: speed)", \
     data(file) using "re":(unstable(column("re"), column("im"))) with points pt 6 ps 1.1 lw 1.5 lc rgb "black" title "Re(s) > 0: unstable"
