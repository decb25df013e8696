# Draws band_growth_xy.png and band_growth_xy.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'band_growth_xy.png'
set title 'Band growth: x-y projection of band crushes, coloured by strain (pinned.db)'
set size ratio -1
set xlabel 'x [mm]'
set ylabel 'y [mm]'
set cblabel 'axial strain at the crush [-]'
set palette rgbformulae 33,13,10
set key outside bottom center horizontal
set xrange [0:60]
set yrange [0:60]
set label 1 'nucleus' at 34.7332931,30.82059926 point pt 3 ps 3 lw 3 lc rgb 'black' offset 1.5,1.5 front
plot 'band_growth.csv' skip 1 u ($4*1e3):($5*1e3):3 w p pt 7 ps 0.8 lc palette t 'crush inside the band'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'band_growth_xy.svg'
set title 'Band growth: x-y projection of band crushes, coloured by strain (pinned.db)'
set size ratio -1
set xlabel 'x [mm]'
set ylabel 'y [mm]'
set cblabel 'axial strain at the crush [-]'
set palette rgbformulae 33,13,10
set key outside bottom center horizontal
set xrange [0:60]
set yrange [0:60]
set label 1 'nucleus' at 34.7332931,30.82059926 point pt 3 ps 3 lw 3 lc rgb 'black' offset 1.5,1.5 front
plot 'band_growth.csv' skip 1 u ($4*1e3):($5*1e3):3 w p pt 7 ps 0.8 lc palette t 'crush inside the band'
unset output
