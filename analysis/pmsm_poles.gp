# Pole loci of the PMSM closed loops (38) / (39) against the operating-point speed (paper 001,
# Fig. 5). Data: CSV speed_pu,branch,re,im (obstab pmsm poles). Only the upper half-plane is
# shown, as in the paper (the loci are symmetric about the real axis).
# Extra variables: file (data file name), title_text, xrange / yrange (gnuplot ranges in rad/s,
# e.g. "[-120:20]"), cbmax (speed colour range +-cbmax, p.u.).
load "common.gp"
if (!exists("title_text")) title_text = "Eigenvalues against speed"
set title title_text
set xlabel "Re(s) (rad/s)"
set ylabel "Im(s) (rad/s)"
if (exists("xrange")) eval "set xrange ".xrange
if (exists("yrange")) { eval "set yrange ".yrange } else { set yrange [0:*] }
set cblabel "operating-point speed {/Symbol w}_{m0} (p.u.)"
set palette defined (0 "#2166ac", 0.5 "#bbbbbb", 1 "#b2182b")
if (exists("cbmax")) { eval "set cbrange [-".cbmax.":".cbmax."]" } else { set cbrange [-1:1] }
set key top left
set yzeroaxis lt 1 dt 2 lc rgb "black"
plot data(file) using "re":"im":"speed_pu" with points pt 7 ps 0.45 palette title "eigenvalue"
