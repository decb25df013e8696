# Draws band_histogram.png and band_histogram.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'band_histogram.png'
set title 'Crushed grains against height (all crushes) (pinned.db)'
set grid
set xlabel 'height above the bottom platen / mean diameter D [-]'
set ylabel 'crushes per bin of 1 D [-]'
set style fill solid 0.7 border -1
set boxwidth 0.9 absolute
set key top right
set label 1 'band: 2.959 .. 8 D, centre 5.553 D, 85.71 % of crushes' at graph 0.02,0.95
plot 'band_histogram.csv' skip 1 u 3:($8 > 0.5 ? $7 : 1/0) w boxes lc rgb '#c0392b' t 'inside the band', '' skip 1 u 3:($8 > 0.5 ? 1/0 : $7) w boxes lc rgb '#aaaaaa' t 'outside'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'band_histogram.svg'
set title 'Crushed grains against height (all crushes) (pinned.db)'
set grid
set xlabel 'height above the bottom platen / mean diameter D [-]'
set ylabel 'crushes per bin of 1 D [-]'
set style fill solid 0.7 border -1
set boxwidth 0.9 absolute
set key top right
set label 1 'band: 2.959 .. 8 D, centre 5.553 D, 85.71 % of crushes' at graph 0.02,0.95
plot 'band_histogram.csv' skip 1 u 3:($8 > 0.5 ? $7 : 1/0) w boxes lc rgb '#c0392b' t 'inside the band', '' skip 1 u 3:($8 > 0.5 ? 1/0 : $7) w boxes lc rgb '#aaaaaa' t 'outside'
unset output
