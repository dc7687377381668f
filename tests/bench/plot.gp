# Speed next to error: one point per run of comp_bench's 8-layer chain (in memory and as
# commands on files) and of the 10,000-layer chain. Called by run.sh as
#   gnuplot -e "data='plot.tsv'; out='bench-speed-error.png'" tests/bench/plot.gp
if (!exists("data")) data = 'plot.tsv'
if (!exists("out")) out = 'bench-speed-error.png'
set terminal pngcairo size 960,640 font ",9"
set output out
set datafile separator "\t"
set logscale xy
set format y "10^{%L}"
set xlabel "throughput, million pixel-operations per second (output pixels x binary operators; log)"
set ylabel "max abs error vs float64 reference (log; 0 drawn at 1e-10)"
set title "comp: speed vs error (8-layer over chain, 3840x2160 float RGBA, in memory and as commands; 10k-layer chain, 64x64)"
set grid
set key outside right top
set offsets graph 0.05, graph 0.3, graph 0.1, graph 0.1
plot data using 2:($4==0 ? $3 : 1/0) with points pt 7 ps 1.4 lc rgb "#1f77b4" title "comp, in memory", \
     '' using 2:($4==1 ? $3 : 1/0) with points pt 5 ps 1.2 lc rgb "#7f7f7f" title "OIIO, in memory", \
     '' using 2:($4==2 ? $3 : 1/0) with points pt 9 ps 1.6 lc rgb "#2ca02c" title "comp command", \
     '' using 2:($4==3 ? $3 : 1/0) with points pt 11 ps 1.6 lc rgb "#d62728" title "oiiotool / vips", \
     '' using 2:($4==4 ? $3 : 1/0) with points pt 13 ps 1.4 lc rgb "#9467bd" title "10k-layer chain", \
     '' using 2:3:1 with labels offset 0.6,0.3 left rotate by 20 font ",7" notitle
