# Critical frequency w_c of (14) / (19) against rotor speed (paper 002). Data: CSV
# speed_rpm,omega_r,omega_c (obstab im critical), one file per gain design.
# Extra variables: files, titles (space-separated; '_' shown as a space).
load "common.gp"
set title "Critical frequency of condition (13)"
set xlabel "rotor speed (r/min)"
set ylabel "critical frequency {/Symbol w}_c (rad/s)"
set key top left
label(i) = system("echo ".word(titles, i)." | tr _ ' '")
plot for [i=1:words(files)] data(word(files, i)) using "speed_rpm":"omega_c" with lines lw 2 title label(i)
