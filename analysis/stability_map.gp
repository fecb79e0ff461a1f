# Stability map on a two-parameter grid. Data: CSV with the two grid columns and either a column
# stable (1 stable, 0 unstable; obstab im map) or a verdict column of strings stable / marginal /
# unstable (obstab pmsm map; give its name in verdictcol). The grid points are drawn as filled
# cells (gnuplot "with image"), so the data must be a full rectangular grid in the order the
# obstab commands write it (one grid column varying fastest).
# For the IM speed x slip map (xcol speed_rpm, ycol slip) the four quadrants are labelled:
# regenerating where speed and slip have opposite signs.
# Extra variables: file, xcol, ycol (column names), verdictcol, xlabel_text, ylabel_text, title_text,
# xrange / yrange (gnuplot ranges, optional), hline / hline_text (a horizontal line at y = hline
# with its label, optional).
load "common.gp"
set title title_text
set xlabel xlabel_text
set ylabel ylabel_text
if (exists("xrange")) eval "set xrange ".xrange
if (exists("yrange")) eval "set yrange ".yrange
set autoscale fix
set key outside right top
set tics front
unset grid
# 0 stable, 1 marginal, 2 unstable
if (exists("verdictcol")) {
  code(dummy) = strcol(verdictcol) eq "unstable" ? 2 : (strcol(verdictcol) eq "marginal" ? 1 : 0)
} else {
  code(dummy) = column("stable") > 0.5 ? 0 : 2
}
# discrete: one colour per code (repeated positions give sharp steps)
set palette defined (0 "#4dac26", 1 "#4dac26", 1 "#f1a340", 2 "#f1a340", 2 "#d01c8b", 3 "#d01c8b")
set cbrange [-0.5:2.5]
unset colorbox
if (xcol eq "speed_rpm" && ycol eq "slip") {
  set style textbox opaque noborder
  set label 1 "regenerating" at graph 0.02, 0.96 left front boxed
  set label 2 "motoring" at graph 0.98, 0.96 right front boxed
  set label 3 "motoring" at graph 0.02, 0.04 left front boxed
  set label 4 "regenerating" at graph 0.98, 0.04 right front boxed
}
if (exists("hline")) {
  set arrow 10 from graph 0, first hline to graph 1, first hline nohead front lw 2 dt 2 lc rgb "black"
  set label 10 (exists("hline_text") ? hline_text : "") at graph 0.02, first hline offset 0, 0.7 left front
}
plot data(file) using xcol:ycol:(code(0)) with image notitle, \
     keyentry with boxes fs solid fc rgb "#4dac26" title "stable", \
     keyentry with boxes fs solid fc rgb "#d01c8b" title "unstable", \
     keyentry with boxes fs solid fc rgb "#f1a340" title "marginal"
