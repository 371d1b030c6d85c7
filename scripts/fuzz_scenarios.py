#!/usr/bin/env python3
"""Random scenarios for robustness sweeps beyond the suite (docs/experiments.md, "The
carpet prior"): every section and event kind of docs/scenarios.md, with values drawn
across their allowed ranges, on every field and robot.

    python3 scripts/fuzz_scenarios.py N SEED OUTDIR

Writes OUTDIR/fz-SEED-NNN.toml (N files; the same SEED gives the same files). Poses are
drawn 0.6 m inside the carpet, so a few files are refused with a located error (a start
on a goal post, two robots overlapping): that is part of what is checked. Run each with
`fieldsim run FILE -d DETECTOR -l ...` and check the outputs with
`python3 scripts/off_carpet.py OUT_ROOT OUTDIR`.
"""
import random, sys, os
N, SEED, OUT = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
os.makedirs(OUT, exist_ok=True)
HALF = {'four-legged-2007': (3.0, 2.0), 'spl-2008': (3.7, 2.7), 'spl-2020': (5.2, 3.7)}
ROBOTS = ['aibo-ers7', 'nao-v3', 'nao-v6']
r = random.Random(SEED)
def pos(field, m=0.6):
    hx, hy = HALF[field]
    return r.uniform(-hx + m, hx - m), r.uniform(-hy + m, hy - m)
for i in range(N):
    field = r.choice(list(HALF))
    L = []
    L.append(f'description = "fuzz {SEED}-{i}"')
    L.append(f'field = "{field}"')
    if r.random() < 0.3:
        L.append(f'robot = "{r.choice(ROBOTS)}"')
    dur = round(r.uniform(5, 40), 2)
    L.append(f'duration_s = {dur}')
    if r.random() < 0.3:
        L.append(f'frame_rate_hz = {r.choice([10, 15, 25, 30, 60])}')
    if r.random() < 0.25:
        L.append('control = "closed-loop"')
    x, y = pos(field)
    L.append(f'[start]\nx_m = {x:.3f}\ny_m = {y:.3f}\ntheta_deg = {r.uniform(-180,180):.1f}')
    if r.random() < 0.2:
        L.append(f'announced = {r.choice(["false", "true"])}')
    wps = []
    for _ in range(r.randint(1, 5)):
        wx, wy = pos(field)
        t = f', theta_deg = {r.uniform(-180,180):.1f}' if r.random() < 0.4 else ''
        wps.append(f'{{ x_m = {wx:.3f}, y_m = {wy:.3f}{t} }}')
    L.append('[tour]\nwaypoints = [' + ', '.join(wps) + ']')
    if r.random() < 0.3:
        L.append('looping = false')
    if r.random() < 0.3:
        L.append(f'[controller]\nspeed_mps = {r.uniform(0.05, 2):.2f}\nmax_turn_deg_per_s = {r.uniform(10, 720):.1f}')
    if r.random() < 0.3:
        if r.random() < 0.5:
            L.append(f'[head]\npattern = "fixed"\nyaw_deg = {r.uniform(-80,80):.1f}\npitch_deg = {r.uniform(-20,20):.1f}')
        else:
            L.append(f'[head]\npattern = "sweep"\nyaw_amplitude_deg = {r.uniform(0,85):.1f}\nperiod_s = {r.uniform(0.5,10):.2f}')
    if r.random() < 0.4:
        L.append(f'[odometry]\nsigma_x_per_m = {r.uniform(0,0.5):.3f}\nbias_x = {r.uniform(-0.3,0.3):.3f}\nbias_theta_deg_per_s = {r.uniform(-10,10):.2f}')
    if r.random() < 0.5:
        L.append(f'[lighting]\nilluminance = {r.uniform(0.2, 3):.2f}\ncolour_temperature_k = {r.uniform(2500, 10000):.0f}\ngradient = {r.uniform(-0.9,0.9):.2f}\ngradient_direction_deg = {r.uniform(-180,180):.0f}')
    if r.random() < 0.4:
        L.append(f'[sensor]\nexposure_ms = {r.uniform(1, 40):.1f}\ngain = {r.uniform(0.5, 8):.2f}\nread_noise = {r.uniform(0, 0.05):.3f}\nhead_encoder_sigma_deg = {r.uniform(0, 3):.2f}\ndrop_rate = {r.uniform(0, 0.5):.2f}\nlatency_ms = {r.uniform(0, 200):.0f}')
    if r.random() < 0.4:
        bx, by = pos(field)
        L.append(f'[ball]\nx_m = {bx:.3f}\ny_m = {by:.3f}')
        ball = True
    else:
        ball = False
    if r.random() < 0.3:
        L.append(f'[oracle]\nrange_sigma_rel = {r.uniform(0,0.5):.2f}\ndropout = {r.uniform(0,0.9):.2f}\nfalse_positive = {r.uniform(0,0.5):.2f}')
    for k in range(r.randint(0, 2)):
        ox, oy = pos(field)
        tour = ', '.join(f'{{ x_m = {a:.2f}, y_m = {b:.2f} }}' for a, b in [pos(field) for _ in range(r.randint(0, 3))])
        L.append(f'[[others]]\nstart = {{ x_m = {ox:.3f}, y_m = {oy:.3f}, theta_deg = {r.uniform(-180,180):.0f} }}\ntour = [{tour}]')
    if r.random() < 0.4:
        L.append(f'[vary]\nstart_radius_m = {r.uniform(0,0.5):.2f}\nstart_theta_deg = [-30, 30]\nwaypoint_jitter_m = {r.uniform(0,0.5):.2f}\nevent_jitter_s = {r.uniform(0,3):.1f}\nkidnap_radius_m = {r.uniform(0,0.5):.2f}')
    kinds = ['kidnap', 'lighting', 'push', 'fall', 'blur', 'occluder', 'exposure', 'odometry', 'drop_frames', 'penalty'] + (['kick'] if ball else [])
    for _ in range(r.randint(0, 4)):
        k = r.choice(kinds); at = round(r.uniform(0, dur * 0.9), 2)
        e = f'[[events]]\nat_s = {at}\nkind = "{k}"'
        if k == 'kidnap':
            c = r.random()
            if c < 0.3: e += '\nto = "mirror"'
            elif c < 0.5: e += '\nto = "random"'
            elif c < 0.7: e += f'\nby = {{ x_m = {r.uniform(-1,1):.2f}, y_m = {r.uniform(-1,1):.2f}, theta_deg = {r.uniform(-180,180):.0f} }}'
            else:
                kx, ky = pos(field); e += f'\nto = {{ x_m = {kx:.3f}, y_m = {ky:.3f}, theta_deg = {r.uniform(-180,180):.0f} }}'
        elif k == 'lighting':
            e += f'\nilluminance = {r.uniform(0.1, 4):.2f}\nramp_s = {r.uniform(0, 5):.1f}'
        elif k == 'push':
            e += f'\nimpulse_x_ns = {r.uniform(-10,10):.2f}\nimpulse_y_ns = {r.uniform(-10,10):.2f}'
        elif k == 'fall':
            e += f'\nduration_s = {r.uniform(0.5, 5):.1f}'
        elif k == 'blur':
            e += f'\npx = {r.uniform(0, 30):.1f}\nduration_s = {r.uniform(0.5, 5):.1f}'
        elif k == 'occluder':
            ax, ay = pos(field, 0.2)
            e += f'\nfrom_m = [{ax:.2f}, {ay:.2f}]\nto_m = [{ax + r.uniform(-1,1):.2f}, {ay + r.uniform(-1,1):.2f}]\ntop_m = {r.uniform(0.1, 2):.2f}\nduration_s = {r.uniform(0.5, 10):.1f}'
            if r.random() < 0.5: e += f'\nvelocity_mps = [{r.uniform(-1,1):.2f}, {r.uniform(-1,1):.2f}]'
        elif k == 'exposure':
            e += f'\nexposure_ms = {r.uniform(0.1, 100):.1f}'
        elif k == 'odometry':
            e += f'\nbias_x = {r.uniform(-0.5,0.5):.2f}'
        elif k == 'drop_frames':
            e += f'\nduration_s = {r.uniform(0.1, 5):.1f}'
        elif k == 'penalty':
            e += f'\nduration_s = {r.uniform(0.5, 10):.1f}'
            if r.random() < 0.5: e += '\nannounced = true'
        elif k == 'kick':
            e += f'\nvelocity_mps = [{r.uniform(-5,5):.2f}, {r.uniform(-5,5):.2f}]'
        L.append(e)
    open(os.path.join(OUT, f'fz-{SEED}-{i:03d}.toml'), 'w').write('\n'.join(L) + '\n')
