# Stability map on a two-parameter grid. Data: CSV with the two grid columns, max_real_part and
# stable (1 stable, 0 unstable; obstab pmsm map / obstab im map).
# Extra variables: file, xcol, ycol (column names), xlabel_text, ylabel_text, title_text.
load "common.gp"
set title title_text
set xlabel xlabel_text
set ylabel ylabel_text
set key outside right top
set style fill solid
plot data(file) using xcol:(column("stable") > 0.5 ? column(ycol) : 1/0) with points pt 5 ps 0.6 lc rgb "#4dac26" title "stable", \
     data(file) using xcol:(column("stable") > 0.5 ? 1/0 : column(ycol)) with points pt 5 ps 0.6 lc rgb "#d01c8b" title "unstable"
