/**
 * @file gen_fuzz_corpus.c
 * @brief Writes the seed corpora of the lab fuzz harnesses:
 *        tests/fuzz/corpus/{c3d,trc,table}/. Run from the repository root:
 *          make lab-fuzz-corpus
 *        The output is committed; rerun only when the formats change.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "c3d_writer.h"

static int save(const char *dir, const char *name, const void *buf, size_t len)
{
    char path[512];
    snprintf(path, sizeof path, "tests/fuzz/corpus/%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (f == NULL || fwrite(buf, 1, len, f) != len) {
        perror(path);
        if (f != NULL)
            fclose(f);
        return 1;
    }
    return fclose(f) != 0;
}

static int c3d_seeds(void)
{
    enum { NP = 2, NF = 3, NA = 8, PER = 2 };
    double xyz[NF * NP * 3], analog[NF * PER * NA];
    int invalid[NF * NP] = {0, 0, 1, 0, 0, 0};
    for (size_t i = 0; i < NF * NP * 3; i++)
        xyz[i] = 10.0 * (double)i - 30.0;
    for (size_t i = 0; i < NF * PER * NA; i++)
        analog[i] = (double)(i % 13) * 7.0 - 20.0;
    int bad = 0;
    for (int proc = 84; proc <= 86; proc++)
        for (int fl = 0; fl <= 1; fl++)
            for (int type = 2; type <= 4; type += 2) {
                c3dw_spec s;
                memset(&s, 0, sizeof s);
                s.proc = proc;
                s.float_storage = fl;
                s.scale = 0.5;
                s.rate = 50;
                s.units = "mm";
                s.first_frame = 1;
                s.n_points = NP;
                s.n_frames = NF;
                s.xyz = xyz;
                s.invalid = invalid;
                s.residual_byte = 3;
                s.n_analog = NA;
                s.per_frame = PER;
                s.analog = analog;
                s.n_plates = 1;
                s.plates[0].type = type;
                static const double cn[12] = {500, 600, 0, 0, 600, 0, 0, 0, 0, 500, 0, 0};
                memcpy(s.plates[0].corners, cn, sizeof cn);
                s.plates[0].origin[2] = -40;
                for (int k = 0; k < 8; k++)
                    s.plates[0].channel[k] = k + 1;
                for (int k = 0; k < 6; k++)
                    s.plates[0].cal[k * 6 + k] = 1.0;
                size_t len;
                unsigned char *buf = c3dw_write(&s, &len);
                if (buf == NULL)
                    return 1;
                char name[64];
                snprintf(name, sizeof name, "gen_%d_%s_type%d.c3d", proc,
                         fl ? "float" : "int", type);
                bad |= save("c3d", name, buf, len);
                free(buf);
            }
    return bad;
}

static const char TRC1[] =
    "PathFileType\t4\t(X/Y/Z)\tseed.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
    "60.00\t60.00\t3\t2\tmm\t60.00\t1\t3\n"
    "Frame#\tTime\tR.ASIS\t\t\tL.ASIS\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n"
    "1\t0.000000\t617.247620\t1055.275020\t170.781980\t639.606380\t1044.258420\t-88.909790\t\n"
    "2\t0.017000\t617.998110\t1053.217530\t168.513170\t\t\t\t\n"
    "3\t0.033000\t618.1\t1052.0\t167.0\n";

static const char TRC2[] =
    "PathFileType 4 (X/Y/Z) seed2.trc\n"
    "DataRate CameraRate NumFrames NumMarkers Units\n"
    "100 100 1 1 m\n"
    "Frame# Time A\n"
    "X1 Y1 Z1\n"
    "1 0 1e-3 -2.5E+1 NaN\n";

static const char MOT1[] =
    "subject01_walk1_grf.mot\n"
    "version=1\nnRows=3\nnColumns=10\ninDegrees=yes\nendheader\n"
    "time\tground_force_vx\tground_force_vy\tground_force_vz\tground_force_px\tground_force_py\t"
    "ground_force_pz\tground_torque_x\tground_torque_y\tground_torque_z\n"
    "0\t101.5\t745.4\t-47.4\t0.37\t-0.0075\t0.12\t0\t13.5\t0\n"
    "0.0017\t103.2\t743.0\t-46.8\t0.37\t-0.0075\t0.12\t0\t12.5\t0\n"
    "0.0033\t104.8\t740.7\t-46.2\t0.37\t-0.0075\t0.12\t0\t11.5\t0\n";

static const char MOT2[] =
    "Coordinates\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\n\n"
    "Units are S.I. units (second, meters, Newtons, ...)\n\nendheader\n"
    "time\thip_flexion_r\tknee_angle_r\n"
    "      0.00000000\t     -0.5\t     0.1\n"
    "      0.01666667\t     -0.4\t     0.2\n";

static const char CSV1[] =
    "# vertical_axis=+y\n# forward_axis=+x\n"
    "time_s,LASI_x_mm,LASI_y_mm,LASI_z_mm,R_force_x_N,R_force_y_N,R_force_z_N,R_cop_x_m,R_cop_y_m,R_cop_z_m\n"
    "0,1,2,3,4,700,6,0.1,0,0.2\n"
    "0.01,1.1,,3.1,4,710,6,0.1,0,0.2\n"
    "0.02,NaN,2.2,3.2,4,720,6,0.1,0,0.2\n";

static const char CSV2[] =
    "time_s;knee_x_cm;knee_y_cm\n0;1,5;2\n0.1;1.6;2.1\n";

int main(void)
{
    int bad = c3d_seeds();
    bad |= save("trc", "seed1.trc", TRC1, sizeof TRC1 - 1);
    bad |= save("trc", "seed2.trc", TRC2, sizeof TRC2 - 1);
    bad |= save("table", "grf.mot", MOT1, sizeof MOT1 - 1);
    bad |= save("table", "ik.mot", MOT2, sizeof MOT2 - 1);
    bad |= save("table", "markers_forces.csv", CSV1, sizeof CSV1 - 1);
    bad |= save("table", "semicolon.csv", CSV2, sizeof CSV2 - 1);
    return bad;
}
