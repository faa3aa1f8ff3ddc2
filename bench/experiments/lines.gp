# Lines from the columns of a whitespace-separated data file whose first line names its columns
# (quoted names; "-" marks a missing value). `lcgi experiments` (src/lcgi/app/experiments*.cpp)
# draws Figs 5.3, 5.6-5.8, 5.10 and 5.11 with it: it writes plots/<name>.gp = these variables +
# a copy of this file, and runs gnuplot on it from the output folder:
#   outfile     the PNG to write            datafile   the data file
#   plottitle   title                       xlabel, ylabel, y2label   axis labels
#   y1cols      columns on the left axis, e.g. '2 3' (column 1 is x)
#   y2cols      columns on the right axis (dashed lines); '' for none
#   logx, logy  1 for a logarithmic axis    points     1 to mark the data points
if (!exists("y2cols")) y2cols = ''
if (!exists("y2label")) y2label = ''
if (!exists("plottitle")) plottitle = ''
if (!exists("logx")) logx = 0
if (!exists("logy")) logy = 0
if (!exists("points")) points = 0

set terminal pngcairo size 900,480 font "sans,10"
set output outfile
set title plottitle
set xlabel xlabel
set ylabel ylabel
set key outside right top vertical
set grid
set datafile missing "-"
if (logx) { set logscale x }
if (logy) { set logscale y }
style = points ? "linespoints pt 7 ps 0.6" : "lines"
if (strlen(y2cols) > 0) {
  set y2label y2label
  set ytics nomirror
  set y2tics
}
if (strlen(y2cols) > 0) {
  plot for [c in y1cols] datafile using 1:(column(int(c))) with @style lw 1.5 title columnhead(int(c)), \
       for [c in y2cols] datafile using 1:(column(int(c))) axes x1y2 with @style lw 1.5 dt 2 title columnhead(int(c))
} else {
  plot for [c in y1cols] datafile using 1:(column(int(c))) with @style lw 1.5 title columnhead(int(c))
}
