# Stability map on a two-parameter grid. Data: CSV with the two grid columns and either a column
# stable (1 stable, 0 unstable; obstab im map) or a verdict column of strings stable / marginal /
# unstable (obstab pmsm map; give its name in verdictcol).
# Extra variables: file, xcol, ycol (column names), verdictcol, xlabel_text, ylabel_text, title_text.
load "common.gp"
set title title_text
set xlabel xlabel_text
set ylabel ylabel_text
set key outside right top
set style fill solid
if (exists("verdictcol")) {
  is(v) = strcol(verdictcol) eq v
} else {
  is(v) = (v eq "stable") ? column("stable") > 0.5 : ((v eq "unstable") ? column("stable") < 0.5 : 0)
}
plot data(file) using xcol:(is("stable") ? column(ycol) : 1/0) with points pt 5 ps 0.6 lc rgb "#4dac26" title "stable", \
     data(file) using xcol:(is("unstable") ? column(ycol) : 1/0) with points pt 5 ps 0.6 lc rgb "#d01c8b" title "unstable", \
     data(file) using xcol:(is("marginal") ? column(ycol) : 1/0) with points pt 5 ps 0.6 lc rgb "#f1a340" title "marginal"
