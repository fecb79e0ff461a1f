# Observer and motor pole loci of the induction motor against rotor speed (paper 002, Figs. 3
# and 6). Data: CSV speed_rpm,kind,branch,re,im (obstab im poles; kind = motor or observer).
# The motor poles are drawn first (grey rings), the observer poles on top, so that they stay
# visible where they coincide (conventional gains with k = 1).
# Extra variables: file, title_text, xrange / yrange (gnuplot ranges in rad/s).
load "common.gp"
if (!exists("title_text")) title_text = "Observer and motor poles"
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
if (exists("yrange")) eval "set yrange ".yrange
set cblabel "rotor speed (r/min)"
set palette defined (0 "#2166ac", 0.5 "#66bd63", 1 "#b2182b")
set yzeroaxis lt 1 dt 2 lc rgb "black"
set key top left
plot data(file) using "re":(strcol("kind") eq "motor" ? column("im") : 1/0) with points pt 6 ps 0.9 lc rgb "#888888" title "motor poles, A({/Symbol w}_r) of (3)", \
     data(file) using "re":(strcol("kind") eq "observer" ? column("im") : 1/0):"speed_rpm" with points pt 7 ps 0.5 palette title "observer poles, (6) (colour: speed)"
