# Clustered bars, one panel per data file (thesis Fig 5.9: the speed-up of Lightcuts over the
# brute force per VPL set and scene, one panel per tau). Each data file: a first line of quoted
# column names, then one row per cluster: its label (column 1) and one value per bar ("-" =
# missing). `lcgi experiments` writes plots/<name>.gp = these variables + a copy of this file:
#   outfile   the PNG to write
#   files     the data files, space-separated, one panel each
#   titles    the panels' titles, space-separated (no spaces inside a title)
#   ncols     columns per data file (1 + bars per cluster)
#   xlabel, ylabel   axis labels
if (!exists("xlabel")) xlabel = ''

set terminal pngcairo size 1000,700 font "sans,10"
set output outfile
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.8 border -1
set boxwidth 0.9
set datafile missing "-"
set grid y
set key top left
set yrange [0:*]
n = words(files)
set multiplot layout (n + 1) / 2, 2
do for [i = 1:n] {
  set title word(titles, i)
  set xlabel xlabel
  set ylabel ylabel
  plot for [c = 2:ncols] word(files, i) using c:xtic(1) title columnhead(c), \
       1 with lines lc "black" dt 2 notitle
}
unset multiplot
