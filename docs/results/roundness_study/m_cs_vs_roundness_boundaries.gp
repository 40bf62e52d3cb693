# Figure: M_{cs} against roundness
# Restyle freely, then run: gnuplot m_cs_vs_roundness_boundaries.gp
set encoding utf8
set title 'M_{cs} against roundness'
set xlabel 'R (Wadell, after Zheng and Hryciw)'
set ylabel 'M_{cs}'
set grid
set key top left box opaque
set key outside right top
plot_all = "plot 'm_cs_vs_roundness_boundaries.dat' index 0 using 1:2 with points pt 7 ps 1.3 lc 1 title 'walls', 'm_cs_vs_roundness_boundaries.dat' index 1 using 1:2 with lines lw 2 dt 2 lc 1 title 'walls fit', 'm_cs_vs_roundness_boundaries.dat' index 2 using 1:2 with points pt 9 ps 1.3 lc 2 title 'periodic', 'm_cs_vs_roundness_boundaries.dat' index 3 using 1:2 with lines lw 2 dt 2 lc 2 title 'periodic fit'"
set terminal svg size 960,560 dynamic enhanced font 'Sans,12'
set output 'm_cs_vs_roundness_boundaries.svg'
@plot_all
unset output
set terminal pngcairo size 960,560 enhanced font 'Sans,11'
set output 'm_cs_vs_roundness_boundaries.png'
@plot_all
unset output
