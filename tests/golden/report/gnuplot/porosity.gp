# Draws porosity.png and porosity.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'porosity.png'
set title 'Porosity against axial strain (pinned.db)'
set grid
set key top right
set xlabel 'axial strain [-]'
set ylabel 'porosity [-]'
set arrow 1 from 0.04829677747,graph 0 to 0.04829677747,graph 1 nohead dt 2 lc rgb '#888888'
set arrow 2 from 0.1095416667,graph 0 to 0.1095416667,graph 1 nohead dt 2 lc rgb '#888888'
set label 1 'front speed / platen speed: measured -1.575, Olsson Eq. 3 13.61 (phi 0.4208 -> 0.3748)' at graph 0.03,0.06
plot 'stress_strain.csv' skip 1 u 3:8 w l lw 2 lc rgb '#1f4e9c' t 'porosity'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'porosity.svg'
set title 'Porosity against axial strain (pinned.db)'
set grid
set key top right
set xlabel 'axial strain [-]'
set ylabel 'porosity [-]'
set arrow 1 from 0.04829677747,graph 0 to 0.04829677747,graph 1 nohead dt 2 lc rgb '#888888'
set arrow 2 from 0.1095416667,graph 0 to 0.1095416667,graph 1 nohead dt 2 lc rgb '#888888'
set label 1 'front speed / platen speed: measured -1.575, Olsson Eq. 3 13.61 (phi 0.4208 -> 0.3748)' at graph 0.03,0.06
plot 'stress_strain.csv' skip 1 u 3:8 w l lw 2 lc rgb '#1f4e9c' t 'porosity'
unset output
