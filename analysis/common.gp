# Shared style of obstab's figures. Every figure script expects these variables (set with -e):
#   datadir  folder of the CSV data files written by `obstab reproduce` (default ".")
#   outbase  output file without extension                   (default: the script's figure name)
#   fmt      "png" (pngcairo) or "svg"                         (default "png")
# Example: gnuplot -e "datadir='out/data'; outbase='out/fig05a'; fmt='svg'" analysis/pmsm_fig05a.gp
if (!exists("datadir")) datadir = "."
if (!exists("fmt")) fmt = "png"
if (!exists("width")) width = 900
if (!exists("height")) height = 640
if (fmt eq "svg") {
  set terminal svg size width,height dynamic enhanced font "Sans,13" background "white"
} else {
  set terminal pngcairo size width,height enhanced font "Sans,11" background "white"
}
set output outbase.".".fmt
set datafile separator ","
set datafile columnheaders
set grid lc rgb "#d0d0d0"
set key box opaque samplen 2
data(name) = datadir."/".name
