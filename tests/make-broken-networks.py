#!/usr/bin/env python3
# Regenerates tests/broken-networks/ from tests/networks/y-bifurcation.toml: one file per way a description can be
# wrong, each opening with "# expect: <text the error message must contain>". Run from the repository root.
import os
base=open('tests/networks/y-bifurcation.toml').read()
body=base.split('\n',2)[2]  # drop the two header comment lines
cases={
 'duplicate-segment-id': ('duplicate id', lambda s: s.replace('id = 3\nname = "right branch"','id = 2\nname = "right branch"')),
 'unknown-daughter': ('unknown segment id 9', lambda s: s.replace('[[junction.daughter]]\nsegment = 3','[[junction.daughter]]\nsegment = 9')),
 'two-parents': ('has two parents', lambda s: s + '\n[[segment]]\nid = 4\nname = "extra"\nlength_cm = 5.0\nproximal_area_cm2 = 1.0\ndistal_area_cm2 = 1.0\nyoung_modulus_dyn_cm2 = 4.0e6\n\n[[terminal]]\nsegment = 4\nresistance_pru = 5.0\ntime_constant_s = 0.35\n\n[[junction]]\nid = 2\nparent = 4\nparent_entry_length_cm = 0.5\n[[junction.daughter]]\nsegment = 3\ncontraction = 1.0\nentry_length_cm = 0.5\npedley_c = 1.85\n'),
 'cycle': ('lies on a cycle of segments', lambda s: s + ''.join('\n[[segment]]\nid = %d\nname = "loop %d"\nlength_cm = 5.0\nproximal_area_cm2 = 1.0\ndistal_area_cm2 = 1.0\nyoung_modulus_dyn_cm2 = 4.0e6\n' % (i,i) for i in (4,5)) + ''.join('\n[[junction]]\nid = %d\nparent = %d\nparent_entry_length_cm = 0.5\n[[junction.daughter]]\nsegment = %d\ncontraction = 1.0\nentry_length_cm = 0.5\npedley_c = 1.85\n' % (j,a,b) for j,a,b in ((2,4,5),(3,5,4)))),
 'disconnected': ('is disconnected', lambda s: s + '\n[[segment]]\nid = 7\nname = "stray"\nlength_cm = 5.0\nproximal_area_cm2 = 1.0\ndistal_area_cm2 = 1.0\nyoung_modulus_dyn_cm2 = 4.0e6\n\n[[terminal]]\nsegment = 7\nresistance_pru = 5.0\ntime_constant_s = 0.35\n'),
 'zero-length': ('segment 2 ("left branch"), field `length_cm`: must be a positive number', lambda s: s.replace('length_cm = 15.0','length_cm = 0.0',1)),
 'negative-area': ('field `proximal_area_cm2`: must be a positive number, got -2', lambda s: s.replace('proximal_area_cm2 = 2.0','proximal_area_cm2 = -2.0',1)),
 'leaf-without-terminal': ('segment 3 ("right branch"): is a leaf', lambda s: s.replace('[[terminal]]\nsegment = 3\nresistance_pru = 1.8\ntime_constant_s = 0.35\n','')),
 'terminal-on-parent': ('has daughters', lambda s: s.replace('[[terminal]]\nsegment = 3','[[terminal]]\nsegment = 1')),
 'junction-without-daughters': ('junction 1, field `daughter`: has no daughters', lambda s: s.split('[[junction.daughter]]')[0] + '[[terminal]]' + s.split('[[terminal]]',1)[1]),
 'missing-field': ('missing field `length_cm`', lambda s: s.replace('length_cm = 20.0\n','')),
 'mistyped-field': ('invalid type', lambda s: s.replace('length_cm = 20.0','length_cm = "twenty"')),
 'unknown-field': ('unknown field `lenght_cm`', lambda s: s.replace('length_cm = 20.0','lenght_cm = 20.0')),
 'bad-contraction': ('field `contraction`: must lie in', lambda s: s.replace('contraction = 1.0','contraction = 1.4',1)),
 'missing-heart': ("needs [heart] (the thesis's ventricle) or [inlet]", lambda s: s.split('[heart]')[0] + '[loop]' + s.split('[loop]')[1]),
 'bad-toml': ('line', lambda s: s.replace('[reference]','[reference')),
 'truncated': ('line', lambda s: s[:s.index('[[segment]]')+ 40]),
 # Issue #11: numbers out of their documented range (crates/sphygmo/src/network/limits.rs), each named with its unit.
 'huge-length': ('segment 2 ("left branch"), field `length_cm`: must lie in [0.01, 1000] cm, got 1e30 cm', lambda s: s.replace('length_cm = 15.0','length_cm = 1e30',1)),
 'tiny-dx': ('grid, field `target_dx_cm`: must lie in [0.001, 100] cm, got 1e-5 cm', lambda s: s.replace('[heart]','[grid]\ntarget_dx_cm = 1e-5\nmin_nodes = 3\n\n[heart]')),
 'nan-area': ('field `distal_area_cm2`: must be a finite number', lambda s: s.replace('distal_area_cm2 = 2.0','distal_area_cm2 = nan',1)),
 'tiny-area': ('field `distal_area_cm2`: must lie in [1e-4, 100] cm², got 8.311382001013765e-294 cm²', lambda s: s.replace('distal_area_cm2 = 2.0','distal_area_cm2 = 8.311382001013765e-294',1)),
 'huge-area': ('segment 1 ("aorta"), field `proximal_area_cm2`: must lie in [1e-4, 100] cm², got 2e8 cm²', lambda s: s.replace('proximal_area_cm2 = 5.0','proximal_area_cm2 = 2e8',1)),
 'huge-pedley': ('junction 1, daughter 1, field `pedley_c`: must lie in [0, 100], got 1e308', lambda s: s.replace('pedley_c = 1.85','pedley_c = 1e308',1)),
 'sinus-compliance': ('heart, field `sinus_compliance_ml_mmhg`: must lie in [0.005, 1] ml/mmHg, got 1e9 ml/mmHg', lambda s: s.replace('sinus_compliance_ml_mmhg = 0.0667','sinus_compliance_ml_mmhg = 1e9')),
 'negative-compliance': ('terminal on segment 2, field `time_constant_s`: must be a positive number, got -0.35 s; its range is [1e-6, 100] s', lambda s: s.replace('time_constant_s = 0.35','time_constant_s = -0.35',1)),
 'site-fraction': ('site "root", field `fraction`: must lie in [0, 1], got 1.5', lambda s: s.replace('fraction = 0.0','fraction = 1.5')),
 'wave-speed-slope': ('wall, field `wave_speed_pressure_slope_per_mmhg`: 0.05 1/mmHg makes c(P)/c0 = 1 + b·(P − P0) = -6.500 at P = -50 mmHg', lambda s: s.replace('thickness_intercept_cm = 0.0271','thickness_intercept_cm = 0.0271\nwave_speed_pressure_slope_per_mmhg = 0.05')),
 'soft-laplace-wall': ('segment 2 ("left branch"), field `wave_speed_cm_s`: its tube law at node 0', lambda s: s.replace('length_cm = 15.0\nproximal_area_cm2 = 2.0\ndistal_area_cm2 = 2.0\nyoung_modulus_dyn_cm2 = 4.0e6','length_cm = 15.0\nproximal_area_cm2 = 2.0\ndistal_area_cm2 = 2.0\nwave_speed_cm_s = 100.0\ntube_law = "laplace"',1)),
 # Grids too large for memory, refused before anything is allocated.
 'huge-grid-intervals': ('segment 2 ("left branch"), field `grid_intervals`: 1000000000000 intervals give 1000000000001 nodes, more than the limit of 100000 nodes per segment', lambda s: s.replace('length_cm = 15.0','length_cm = 15.0\ngrid_intervals = 1000000000000',1)),
 'huge-segment-grid': ('segment 1 ("aorta"), field `length_cm`: 500 cm at [grid] target_dx_cm = 0.001 cm gives 5.000e5 nodes, more than the limit of 100000 nodes per segment', lambda s: s.replace('[heart]','[grid]\ntarget_dx_cm = 0.001\nmin_nodes = 3\n\n[heart]').replace('length_cm = 20.0','length_cm = 500.5')),
 # Structure.
 'mirrored-root': ('segment 1 ("aorta"), field `mirrored`: the root segment (fed by the heart) cannot be mirrored', lambda s: s.replace('length_cm = 20.0','length_cm = 20.0\nmirrored = true')),
 'root-is-daughter': ('the root segment 2 ("left branch") is a daughter of junction 1', lambda s: s.replace('[heart]\nsegment = 1','[heart]\nsegment = 2')),
 'root-id-u32-max': ('heart, field `segment`: unknown segment id 4294967295', lambda s: s.replace('[heart]\nsegment = 1','[heart]\nsegment = 4294967295')),
 'entry-lengths-exceed-length': ('segment 1 ("aorta"), field `length_cm`: 20 cm is used up by its junctions\' entry lengths, leaving 0.005 cm to simulate', lambda s: s.replace('parent_entry_length_cm = 0.5','parent_entry_length_cm = 19.995')),
}
os.makedirs('tests/broken-networks',exist_ok=True)
for name,(expect,f) in cases.items():
    text=f(body)
    assert text!=body, name
    open('tests/broken-networks/%s.toml'%name,'w').write('# expect: %s\n%s' % (expect,text))
# The node limit over the whole network: the standard case with 99999 intervals in every segment.
std=open('crates/sphygmo/src/network/standard_case.toml').read()
huge=std.replace('[[segment]]\n','[[segment]]\ngrid_intervals = 99999\n')
open('tests/broken-networks/huge-total-nodes.toml','w').write('# expect: grid, field `target_dx_cm`: 1 cm gives 2800000 nodes over the 28 segments, more than the limit of 1000000 in total\n' + huge)
# binary junk: an expect line, then bytes that are not UTF-8
open('tests/broken-networks/binary-junk.toml','wb').write(b'# expect: invalid UTF-8 at line 2\n' + bytes(range(128,256)) + b'\x00\x01\x02 junk')
print(len(cases)+2)
