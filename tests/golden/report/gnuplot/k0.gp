# Draws k0.png and k0.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'k0.png'
set title 'Lateral over axial stress in the elastic range (pinned.db)'
set grid
set xlabel 'axial strain [-]'
set ylabel '(sigma_xx + sigma_yy) / (2 sigma_zz) [-]'
set xrange [0:0.045]
set yrange [0:1]
set arrow 1 from 0.03,graph 0 to 0.03,graph 1 nohead dt 2 lc rgb '#888888'
plot 'stress_strain.csv' skip 1 u 3:15 w l lw 2 lc rgb '#1f4e9c' t 'K = lateral / axial', 0.15 w l dt 2 lw 2 lc rgb '#c0392b' t 'K0 = 0.15'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'k0.svg'
set title 'Lateral over axial stress in the elastic range (pinned.db)'
set grid
set xlabel 'axial strain [-]'
set ylabel '(sigma_xx + sigma_yy) / (2 sigma_zz) [-]'
set xrange [0:0.045]
set yrange [0:1]
set arrow 1 from 0.03,graph 0 to 0.03,graph 1 nohead dt 2 lc rgb '#888888'
plot 'stress_strain.csv' skip 1 u 3:15 w l lw 2 lc rgb '#1f4e9c' t 'K = lateral / axial', 0.15 w l dt 2 lw 2 lc rgb '#c0392b' t 'K0 = 0.15'
unset output
