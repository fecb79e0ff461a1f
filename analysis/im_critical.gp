# Critical frequency w_c of (14) / (19) against rotor speed (paper 002). Data: CSV
# speed_rpm,omega_r,omega_c (obstab im critical), one file per gain design. The electrical rotor
# speed omega_r of the first file is drawn dashed for reference: condition (13),
# w_e (w_e - w_c) > 0, fails for synchronous speeds w_e between 0 and w_c.
# Extra variables: files, titles (space-separated; '_' shown as a space).
load "common.gp"
set title "Critical frequency of condition (13)"
set xlabel "rotor speed (r/min)"
set ylabel "frequency (rad/s, electrical)"
set autoscale xfix
set key top left
label(i) = system("echo ".word(titles, i)." | tr _ ' '")
plot for [i=1:words(files)] data(word(files, i)) using "speed_rpm":"omega_c" with lines lw 2 title "{/Symbol w}_c, ".label(i), \
     data(word(files, 1)) using "speed_rpm":"omega_r" with lines lw 1 dt 2 lc rgb "#555555" title "{/Symbol w}_r (rotor speed, for reference)"
