# Time-domain results of a simulated drive (paper 001 Figs. 7, 10, 13; paper 002 Figs. 8-14):
# stacked panels sharing the time axis (tic labels on the bottom panel only). Data: CSV with a
# column t (s) and the signals (obstab simulate pmsm|im).
# Line styles follow the papers' figures: a column ending in _est (estimate) is dashed, one ending
# in _ref (reference) dotted, any other solid; the legend shows the column names.
# Extra variables: file, title_text, and for panel i = 1..6: p<i> (space-separated column
# names), y<i> (y-axis label with unit; shown as written, not as gnuplot enhanced text) and,
# optionally, logy<i> = 1 for a logarithmic y axis (e.g. an error that decays by decades).
# The figure height grows with the number of panels unless height is given. Example:
#   gnuplot -e "datadir='.'; outbase='fig7'; file='sim.csv'; p1='omega_m omega_m_est'; y1='speed (rad/s)'" timeseries.gp
n = 0
do for [i=1:6] { if (exists("p".i)) { n = i } }
if (!exists("height")) height = 120 + 190 * n
load "common.gp"
if (!exists("title_text")) title_text = ""
ends(s, tail) = strlen(s) >= strlen(tail) && s[strlen(s) - strlen(tail) + 1:] eq tail
dtype(c) = ends(c, "_est") ? 2 : (ends(c, "_ref") ? 3 : 1)
# about four labelled y tics per panel: the step is 1, 2 or 5 times a power of ten
nice(x) = (x / 10**floor(log10(x)) < 1.5 ? 1 : (x / 10**floor(log10(x)) < 3.5 ? 2 : \
          (x / 10**floor(log10(x)) < 7.5 ? 5 : 10))) * 10**floor(log10(x))
# time axis: from the first sample to the last one rounded up at its second significant digit
stats data(file) using "t" nooutput
t_unit = 10**(floor(log10(STATS_max)) - 1)
set xrange [STATS_min : ceil(STATS_max / t_unit - 1e-9) * t_unit]
set multiplot layout n,1 title title_text margins 0.11, 0.75, 60.0 / height, 1 - 40.0 / height spacing 0, 22.0 / height
set key outside right top Left reverse width 1 noenhanced
do for [i=1:n] {
  eval "cols = p".i
  eval "yl = y".i
  set ylabel yl noenhanced
  if (exists("logy".i)) {
    set logscale y
    set ytics autofreq
  } else {
    unset logscale y
    lo = 1e308
    hi = -1e308
    do for [c in cols] {
      stats data(file) using (column(c)) nooutput
      lo = STATS_min < lo ? STATS_min : lo
      hi = STATS_max > hi ? STATS_max : hi
    }
    if (hi > lo) { set ytics nice((hi - lo) / 4.0) } else { set ytics autofreq }
  }
  if (i == n) { set xlabel "time t (s)"; set format x "% h" } else { unset xlabel; set format x "" }
  plot for [c in cols] data(file) using "t":c with lines lw 1.5 dt dtype(c) title c
}
unset multiplot
