# Draws fabric.png and fabric.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 1200,650 font 'Sans,11'
set output 'fabric.png'
set multiplot layout 1,2 title 'Contact-normal fabric (pinned.db)'
set grid
set key top right
set xlabel 'phi, angle of the normal from vertical [deg]'
set ylabel 'probability density [1/deg]'
set xrange [0:90]
plot 'fabric_phi_step0.csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t 'step 0, strain 0, 0 MPa', 'fabric_phi_step0.csv' skip 1 u 3:5 w l dt 2 lc rgb 'black' t 'isotropic'
set xlabel 'theta, azimuth of the normal [deg]'
set xrange [-180:180]
plot 'fabric_theta_step0.csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t 'step 0, strain 0, 0 MPa', 'fabric_theta_step0.csv' skip 1 u 3:5 w l dt 2 lc rgb 'black' t 'isotropic'
unset multiplot
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 1200,650 font 'Sans,11' background '#ffffff'
set output 'fabric.svg'
set multiplot layout 1,2 title 'Contact-normal fabric (pinned.db)'
set grid
set key top right
set xlabel 'phi, angle of the normal from vertical [deg]'
set ylabel 'probability density [1/deg]'
set xrange [0:90]
plot 'fabric_phi_step0.csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t 'step 0, strain 0, 0 MPa', 'fabric_phi_step0.csv' skip 1 u 3:5 w l dt 2 lc rgb 'black' t 'isotropic'
set xlabel 'theta, azimuth of the normal [deg]'
set xrange [-180:180]
plot 'fabric_theta_step0.csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t 'step 0, strain 0, 0 MPa', 'fabric_theta_step0.csv' skip 1 u 3:5 w l dt 2 lc rgb 'black' t 'isotropic'
unset multiplot
unset output
