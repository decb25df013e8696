# Draws force_pdf.png and force_pdf.svg; run from the output directory.
set datafile separator ','
set terminal pngcairo noenhanced size 900,650 font 'Sans,11'
set output 'force_pdf.png'
set title 'Maximal normal contact force per grain, outside 9 mm end zones (pinned.db)'
set grid
set xlabel 'fmax / mean fmax [-]'
set ylabel 'probability density [-]'
plot 'force_pdf_step0.csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t 'step 0, strain 0, 0 MPa'
unset output
reset
set datafile separator ','
set terminal svg noenhanced size 900,650 font 'Sans,11' background '#ffffff'
set output 'force_pdf.svg'
set title 'Maximal normal contact force per grain, outside 9 mm end zones (pinned.db)'
set grid
set xlabel 'fmax / mean fmax [-]'
set ylabel 'probability density [-]'
plot 'force_pdf_step0.csv' skip 1 u 3:4 w lp pt 7 ps 0.5 t 'step 0, strain 0, 0 MPa'
unset output
