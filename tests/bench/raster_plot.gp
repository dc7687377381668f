# The rasterizer's time against its error, one point per row of raster_bench --versus-gl:
# comp's process-CPU time over llvmpipe's drawing the same scene (left of 1: comp is faster)
# against comp's mean absolute error against llvmpipe's image. Called by run.sh as
#   gnuplot -e "data='raster.tsv'; out='raster-speed-error.png'" tests/bench/raster_plot.gp
if (!exists("data")) data = 'raster.tsv'
if (!exists("out")) out = 'raster-speed-error.png'
set terminal pngcairo size 960,600 font ",9"
set output out
set datafile separator "\t"
set logscale xy
set format y "10^{%L}"
set xlabel "comp CPU time / llvmpipe CPU time, same scene, same run (log; < 1: comp faster)"
set ylabel "mean abs error of comp vs llvmpipe's image (log)"
set title "comp's rasterizer against Mesa llvmpipe: time vs error per scene (512^2 and 2048^2, 1 and 2 threads)"
set grid
set key inside left top box opaque
set xrange [0.05:4]
set arrow from 1, graph 0 to 1, graph 1 nohead dashtype 2 lc rgb "#555555"
colors = "#1f77b4 #d62728 #2ca02c #9467bd"
t0 = "lit transparent cube"; t1 = "textured floor, fog, mipmaps"; t2 = "shadow-mapped cube"; t3 = "intersecting transparency (OIT)"
plot for [i=0:3] data using ($1==i ? $5 : 1/0):7 with points pt 5+2*i ps 1.5 lc rgb word(colors, i+1) \
         title value(sprintf("t%d", i)), \
     '' using 5:7:(sprintf("%d^2/%dt", $3, $4)) with labels offset 0.8,0.4 left font ",7" notitle
