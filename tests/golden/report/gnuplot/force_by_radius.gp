# Draws force_by_radius.png and force_by_radius.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'force_by_radius.png'
set title 'Mean maximal normal force per radius class (pinned.db)'
set grid
set key top left
set xlabel 'grain radius [mm]'
set ylabel 'mean fmax in the class / mean fmax of all [-]'
plot 'force_by_radius_step0.csv' skip 1 u ($3*1e3):($4 > 0 ? $5 : 1/0) w lp pt 7 t 'step 0, strain 0, 0 MPa'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'force_by_radius.svg'
set title 'Mean maximal normal force per radius class (pinned.db)'
set grid
set key top left
set xlabel 'grain radius [mm]'
set ylabel 'mean fmax in the class / mean fmax of all [-]'
plot 'force_by_radius_step0.csv' skip 1 u ($3*1e3):($4 > 0 ? $5 : 1/0) w lp pt 7 t 'step 0, strain 0, 0 MPa'
unset output
