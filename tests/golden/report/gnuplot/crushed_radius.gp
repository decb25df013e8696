# Draws crushed_radius.png and crushed_radius.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'crushed_radius.png'
set title 'Radius of the crushed particles, around stress drop 1 (the instability: the first at least half the largest) (pinned.db)'
set grid
set key top right
set xrange [0:*]
set offsets 0,0,graph 0.2,0
set xlabel 'radius of the crushed particle [mm]'
set ylabel 'probability density [1/mm]'
plot 'crushed_radius.csv' skip 1 u ($3*1e3):($4/1e3) w histeps lw 2 lc rgb '#999999' t 'before the drop (15 crushes)', 'crushed_radius.csv' skip 1 u ($3*1e3):($5/1e3) w histeps lw 2 lc rgb '#c0392b' t 'during the drop (6 crushes)', 'crushed_radius.csv' skip 1 u ($3*1e3):($6/1e3) w histeps lw 2 lc rgb '#1f4e9c' t 'after the drop (49 crushes)'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'crushed_radius.svg'
set title 'Radius of the crushed particles, around stress drop 1 (the instability: the first at least half the largest) (pinned.db)'
set grid
set key top right
set xrange [0:*]
set offsets 0,0,graph 0.2,0
set xlabel 'radius of the crushed particle [mm]'
set ylabel 'probability density [1/mm]'
plot 'crushed_radius.csv' skip 1 u ($3*1e3):($4/1e3) w histeps lw 2 lc rgb '#999999' t 'before the drop (15 crushes)', 'crushed_radius.csv' skip 1 u ($3*1e3):($5/1e3) w histeps lw 2 lc rgb '#c0392b' t 'during the drop (6 crushes)', 'crushed_radius.csv' skip 1 u ($3*1e3):($6/1e3) w histeps lw 2 lc rgb '#1f4e9c' t 'after the drop (49 crushes)'
unset output
