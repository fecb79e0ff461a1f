# Time-domain results of a simulated drive (paper 001 Figs. 7, 10, 13; paper 002 Figs. 8-14):
# stacked panels sharing the time axis. Data: CSV with a column t (s) and the signals (obstab
# simulate pmsm|im).
# Extra variables: file, title_text, and for panel i = 1..6: p<i> (space-separated column
# names) and y<i> (y-axis label with unit). Example:
#   gnuplot -e "datadir='.'; outbase='fig7'; file='sim.csv'; p1='omega_m omega_m_est'; y1='speed (rad/s)'" timeseries.gp
if (!exists("height")) height = 900
load "common.gp"
if (!exists("title_text")) title_text = ""
n = 0
do for [i=1:6] { if (exists("p".i)) { n = i } }
set multiplot layout n,1 title title_text
set key outside right top Left reverse width 1
set lmargin 12
set rmargin 22
do for [i=1:n] {
  eval "cols = p".i
  eval "yl = y".i
  set ylabel yl
  if (i == n) { set xlabel "time t (s)" } else { unset xlabel }
  plot for [c in cols] data(file) using "t":c with lines lw 1.5 title c noenhanced
}
unset multiplot
