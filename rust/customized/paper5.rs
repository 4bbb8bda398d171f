//! The customized model of `paper5`'s structure: generated, do not edit.
//!
//! Written by `customized::tests::generated_model_is_current` from the general kernels
//! (`FAULTARM_BLESS=1 cargo test --release generated_model_is_current` rewrites it). Each
//! kernel performs the general kernel's operations that do not involve a zero parameter, in
//! their order; 26 operations once per model give the 55 parameter expressions they
//! read.

#![allow(clippy::all, unused_parens)]

use crate::dynamics::{KernelModel, MatN, VecN};
use crate::kinematics::Twist;
use crate::lanes::Real;

/// Joints of the structure.
pub const N: usize = 5;

/// Parameter expressions the kernels read.
pub const K: usize = 55;

/// Whether `km` has this structure: its joint count, its twists, and zeros where the
/// customized model assumes them.
pub fn matches(km: &KernelModel<f64>) -> bool {
    km.n() == 5
        && km.joints[0].twist == Twist::Zero
        && km.joints[1].twist == Twist::Quarter
        && km.joints[2].twist == Twist::Zero
        && km.joints[3].twist == Twist::Zero
        && km.joints[4].twist == Twist::Quarter
        && km.joints[0].origin[0] == 0.0
        && km.joints[0].origin[1] == 0.0
        && km.joints[0].com[0] == 0.0
        && km.joints[0].com[1] == 0.0
        && km.joints[0].inertia[(1, 0)] == 0.0
        && km.joints[0].inertia[(2, 0)] == 0.0
        && km.joints[0].inertia[(0, 1)] == 0.0
        && km.joints[0].inertia[(2, 1)] == 0.0
        && km.joints[0].inertia[(0, 2)] == 0.0
        && km.joints[0].inertia[(1, 2)] == 0.0
        && km.joints[0].first_moment[0] == 0.0
        && km.joints[0].first_moment[1] == 0.0
        && km.joints[0].inertia_origin[(1, 0)] == 0.0
        && km.joints[0].inertia_origin[(2, 0)] == 0.0
        && km.joints[0].inertia_origin[(0, 1)] == 0.0
        && km.joints[0].inertia_origin[(2, 1)] == 0.0
        && km.joints[0].inertia_origin[(0, 2)] == 0.0
        && km.joints[0].inertia_origin[(1, 2)] == 0.0
        && km.joints[1].origin[0] == 0.0
        && km.joints[1].origin[1] == 0.0
        && km.joints[1].origin[2] == 0.0
        && km.joints[1].com[1] == 0.0
        && km.joints[1].com[2] == 0.0
        && km.joints[1].inertia[(1, 0)] == 0.0
        && km.joints[1].inertia[(2, 0)] == 0.0
        && km.joints[1].inertia[(0, 1)] == 0.0
        && km.joints[1].inertia[(2, 1)] == 0.0
        && km.joints[1].inertia[(0, 2)] == 0.0
        && km.joints[1].inertia[(1, 2)] == 0.0
        && km.joints[1].first_moment[1] == 0.0
        && km.joints[1].first_moment[2] == 0.0
        && km.joints[1].inertia_origin[(1, 0)] == 0.0
        && km.joints[1].inertia_origin[(2, 0)] == 0.0
        && km.joints[1].inertia_origin[(0, 1)] == 0.0
        && km.joints[1].inertia_origin[(2, 1)] == 0.0
        && km.joints[1].inertia_origin[(0, 2)] == 0.0
        && km.joints[1].inertia_origin[(1, 2)] == 0.0
        && km.joints[2].origin[1] == 0.0
        && km.joints[2].origin[2] == 0.0
        && km.joints[2].com[1] == 0.0
        && km.joints[2].com[2] == 0.0
        && km.joints[2].inertia[(1, 0)] == 0.0
        && km.joints[2].inertia[(2, 0)] == 0.0
        && km.joints[2].inertia[(0, 1)] == 0.0
        && km.joints[2].inertia[(2, 1)] == 0.0
        && km.joints[2].inertia[(0, 2)] == 0.0
        && km.joints[2].inertia[(1, 2)] == 0.0
        && km.joints[2].first_moment[1] == 0.0
        && km.joints[2].first_moment[2] == 0.0
        && km.joints[2].inertia_origin[(1, 0)] == 0.0
        && km.joints[2].inertia_origin[(2, 0)] == 0.0
        && km.joints[2].inertia_origin[(0, 1)] == 0.0
        && km.joints[2].inertia_origin[(2, 1)] == 0.0
        && km.joints[2].inertia_origin[(0, 2)] == 0.0
        && km.joints[2].inertia_origin[(1, 2)] == 0.0
        && km.joints[3].origin[1] == 0.0
        && km.joints[3].origin[2] == 0.0
        && km.joints[3].com[0] == 0.0
        && km.joints[3].com[2] == 0.0
        && km.joints[3].inertia[(1, 0)] == 0.0
        && km.joints[3].inertia[(2, 0)] == 0.0
        && km.joints[3].inertia[(0, 1)] == 0.0
        && km.joints[3].inertia[(2, 1)] == 0.0
        && km.joints[3].inertia[(0, 2)] == 0.0
        && km.joints[3].inertia[(1, 2)] == 0.0
        && km.joints[3].first_moment[0] == 0.0
        && km.joints[3].first_moment[2] == 0.0
        && km.joints[3].inertia_origin[(1, 0)] == 0.0
        && km.joints[3].inertia_origin[(2, 0)] == 0.0
        && km.joints[3].inertia_origin[(0, 1)] == 0.0
        && km.joints[3].inertia_origin[(2, 1)] == 0.0
        && km.joints[3].inertia_origin[(0, 2)] == 0.0
        && km.joints[3].inertia_origin[(1, 2)] == 0.0
        && km.joints[4].origin[0] == 0.0
        && km.joints[4].origin[2] == 0.0
        && km.joints[4].com[0] == 0.0
        && km.joints[4].com[1] == 0.0
        && km.joints[4].inertia[(1, 0)] == 0.0
        && km.joints[4].inertia[(2, 0)] == 0.0
        && km.joints[4].inertia[(0, 1)] == 0.0
        && km.joints[4].inertia[(2, 1)] == 0.0
        && km.joints[4].inertia[(0, 2)] == 0.0
        && km.joints[4].inertia[(1, 2)] == 0.0
        && km.joints[4].first_moment[0] == 0.0
        && km.joints[4].first_moment[1] == 0.0
        && km.joints[4].inertia_origin[(1, 0)] == 0.0
        && km.joints[4].inertia_origin[(2, 0)] == 0.0
        && km.joints[4].inertia_origin[(0, 1)] == 0.0
        && km.joints[4].inertia_origin[(2, 1)] == 0.0
        && km.joints[4].inertia_origin[(0, 2)] == 0.0
        && km.joints[4].inertia_origin[(1, 2)] == 0.0
        && km.gravity[0] == 0.0
        && km.gravity[1] == 0.0
}

/// The parameter expressions of `km` (a model for which `matches` holds).
pub fn hoist<T: Real>(km: &KernelModel<T>) -> [T; K] {
    let x5 = km.joints[0].inertia[(2, 2)];
    let x9 = km.joints[0].inertia_origin[(2, 2)];
    let x10 = km.joints[0].armature;
    let x11 = km.joints[1].mass;
    let x12 = km.joints[1].com[0];
    let x13 = km.joints[1].inertia[(0, 0)];
    let x14 = km.joints[1].inertia[(1, 1)];
    let x15 = km.joints[1].inertia[(2, 2)];
    let x16 = km.joints[1].first_moment[0];
    let x17 = km.joints[1].inertia_origin[(0, 0)];
    let x18 = km.joints[1].inertia_origin[(1, 1)];
    let x19 = km.joints[1].inertia_origin[(2, 2)];
    let x20 = km.joints[1].armature;
    let x21 = km.joints[2].origin[0];
    let x22 = km.joints[2].mass;
    let x23 = km.joints[2].com[0];
    let x24 = km.joints[2].inertia[(0, 0)];
    let x25 = km.joints[2].inertia[(1, 1)];
    let x26 = km.joints[2].inertia[(2, 2)];
    let x27 = km.joints[2].first_moment[0];
    let x28 = km.joints[2].inertia_origin[(0, 0)];
    let x29 = km.joints[2].inertia_origin[(1, 1)];
    let x30 = km.joints[2].inertia_origin[(2, 2)];
    let x31 = km.joints[2].armature;
    let x32 = km.joints[3].origin[0];
    let x33 = km.joints[3].mass;
    let x34 = km.joints[3].com[1];
    let x35 = km.joints[3].inertia[(0, 0)];
    let x36 = km.joints[3].inertia[(1, 1)];
    let x37 = km.joints[3].inertia[(2, 2)];
    let x38 = km.joints[3].first_moment[1];
    let x39 = km.joints[3].inertia_origin[(0, 0)];
    let x40 = km.joints[3].inertia_origin[(1, 1)];
    let x41 = km.joints[3].inertia_origin[(2, 2)];
    let x42 = km.joints[3].armature;
    let x43 = km.joints[4].origin[1];
    let x44 = km.joints[4].mass;
    let x45 = km.joints[4].com[2];
    let x46 = km.joints[4].inertia[(0, 0)];
    let x47 = km.joints[4].inertia[(1, 1)];
    let x48 = km.joints[4].inertia[(2, 2)];
    let x49 = km.joints[4].first_moment[2];
    let x50 = km.joints[4].inertia_origin[(0, 0)];
    let x51 = km.joints[4].inertia_origin[(1, 1)];
    let x52 = km.joints[4].inertia_origin[(2, 2)];
    let x53 = km.joints[4].armature;
    let x54 = km.gravity[2];
    let x70 = -x54;
    let x440 = -x49;
    let x441 = x43 * x43;
    let x442 = x44 * x441;
    let x443 = x43 * x440;
    let x444 = T::splat(2.0) * x443;
    let x445 = x442 + x444;
    let x446 = x43 * x44;
    let x447 = x440 + x446;
    let x448 = x43 * x447;
    let x449 = x445 - x448;
    let x450 = x449 - x443;
    let x461 = x50 - x51;
    let x465 = x52 + x450;
    let x467 = x33 + x44;
    let x468 = x38 + x447;
    let x470 = x40 + x465;
    let x475 = x32 * x32;
    let x476 = x467 * x475;
    let x480 = x32 * x467;
    let x506 = x22 + x467;
    let x517 = x21 * x21;
    let x518 = x506 * x517;
    let x522 = x21 * x506;
    let x619 = -x468;
    let x639 = -x52;
    [x5, x9, x10, x11, x12, x13, x14, x15, x16, x17, x18, x19, x20, x21, x22, x23, x24, x25, x26, x27, x28, x29, x30, x31, x32, x33, x34, x35, x36, x37, x39, x41, x42, x43, x44, x45, x46, x47, x48, x50, x51, x52, x53, x54, x70, x445, x461, x468, x470, x476, x480, x518, x522, x619, x639]
}

/// Bias torques C(q, q̇) q̇ + g(q) into `tau` and mass matrix H(q) into `h`, from the sines and cosines `sc` of θ + q, the velocities `qd` and the parameter
/// expressions `k`: 474 operations.
#[inline(always)]
pub fn bias_and_mass<T: Real>(
    k: &[T; K],
    sc: &[(T, T); N],
    qd: &[T; N],
    h: &mut MatN<T>, tau: &mut VecN<T>,
) {
    let x57 = sc[1].0;
    let x58 = sc[1].1;
    let x59 = sc[2].0;
    let x60 = sc[2].1;
    let x61 = sc[3].0;
    let x62 = sc[3].1;
    let x63 = sc[4].0;
    let x64 = sc[4].1;
    let x65 = qd[0];
    let x66 = qd[1];
    let x67 = qd[2];
    let x68 = qd[3];
    let x69 = qd[4];
    let x74 = x57 * x65;
    let x76 = x58 * x65;
    let x77 = x66 * x76;
    let x78 = x66 * x74;
    let x79 = -x78;
    let x80 = x57 * k[44];
    let x81 = x58 * k[44];
    let x82 = k[4] * x79;
    let x83 = -x82;
    let x84 = k[4] * x66;
    let x85 = k[4] * x76;
    let x86 = -x85;
    let x90 = x74 * x86;
    let x91 = -x90;
    let x92 = x74 * x84;
    let x94 = x81 + x91;
    let x95 = x83 + x92;
    let x97 = k[3] * x94;
    let x98 = k[3] * x95;
    let x99 = k[5] * x77;
    let x100 = k[6] * x79;
    let x101 = k[5] * x74;
    let x102 = k[6] * x76;
    let x103 = k[7] * x66;
    let x104 = x76 * x103;
    let x105 = x66 * x102;
    let x106 = x104 - x105;
    let x107 = x66 * x101;
    let x108 = x74 * x103;
    let x109 = x107 - x108;
    let x110 = x74 * x102;
    let x111 = x76 * x101;
    let x112 = x110 - x111;
    let x113 = x99 + x106;
    let x114 = x100 + x109;
    let x115 = x60 * x74;
    let x116 = x59 * x76;
    let x117 = x115 + x116;
    let x118 = -x59;
    let x119 = x74 * x118;
    let x120 = x60 * x76;
    let x121 = x119 + x120;
    let x122 = x66 + x67;
    let x123 = x60 * x77;
    let x124 = x59 * x79;
    let x125 = x123 + x124;
    let x126 = x77 * x118;
    let x127 = x60 * x79;
    let x128 = x126 + x127;
    let x129 = x67 * x121;
    let x130 = x125 + x129;
    let x131 = x67 * x117;
    let x132 = x128 - x131;
    let x133 = k[13] * x79;
    let x134 = -x133;
    let x135 = k[13] * x66;
    let x136 = k[13] * x76;
    let x137 = -x136;
    let x138 = x76 * x137;
    let x139 = x66 * x135;
    let x140 = x138 - x139;
    let x141 = x74 * x137;
    let x142 = -x141;
    let x143 = x74 * x135;
    let x144 = x134 + x143;
    let x145 = x80 + x140;
    let x146 = x81 + x142;
    let x147 = x60 * x145;
    let x148 = x59 * x146;
    let x149 = x147 + x148;
    let x150 = x118 * x145;
    let x151 = x60 * x146;
    let x152 = x150 + x151;
    let x153 = k[15] * x132;
    let x154 = -x153;
    let x155 = x144 + x154;
    let x156 = k[15] * x122;
    let x157 = k[15] * x121;
    let x158 = -x157;
    let x159 = x121 * x158;
    let x160 = x122 * x156;
    let x161 = x159 - x160;
    let x162 = x117 * x158;
    let x163 = -x162;
    let x164 = x117 * x156;
    let x165 = x149 + x161;
    let x166 = x152 + x163;
    let x167 = x155 + x164;
    let x168 = k[14] * x165;
    let x169 = k[14] * x166;
    let x170 = k[14] * x167;
    let x171 = k[16] * x130;
    let x172 = k[17] * x132;
    let x173 = k[16] * x117;
    let x174 = k[17] * x121;
    let x175 = k[18] * x122;
    let x176 = x121 * x175;
    let x177 = x122 * x174;
    let x178 = x176 - x177;
    let x179 = x122 * x173;
    let x180 = x117 * x175;
    let x181 = x179 - x180;
    let x182 = x117 * x174;
    let x183 = x121 * x173;
    let x184 = x182 - x183;
    let x185 = x171 + x178;
    let x186 = x172 + x181;
    let x187 = x62 * x117;
    let x188 = x61 * x121;
    let x189 = x187 + x188;
    let x190 = -x61;
    let x191 = x117 * x190;
    let x192 = x62 * x121;
    let x193 = x191 + x192;
    let x194 = x68 + x122;
    let x195 = x62 * x130;
    let x196 = x61 * x132;
    let x197 = x195 + x196;
    let x198 = x130 * x190;
    let x199 = x62 * x132;
    let x200 = x198 + x199;
    let x201 = x68 * x193;
    let x202 = x197 + x201;
    let x203 = x68 * x189;
    let x204 = x200 - x203;
    let x205 = k[24] * x132;
    let x206 = -x205;
    let x207 = k[24] * x122;
    let x208 = k[24] * x121;
    let x209 = -x208;
    let x210 = x121 * x209;
    let x211 = x122 * x207;
    let x212 = x210 - x211;
    let x213 = x117 * x209;
    let x214 = -x213;
    let x215 = x117 * x207;
    let x216 = x206 + x215;
    let x217 = x149 + x212;
    let x218 = x152 + x214;
    let x219 = x144 + x216;
    let x220 = x62 * x217;
    let x221 = x61 * x218;
    let x222 = x220 + x221;
    let x223 = x190 * x217;
    let x224 = x62 * x218;
    let x225 = x223 + x224;
    let x226 = k[26] * x202;
    let x227 = x219 + x226;
    let x228 = k[26] * x194;
    let x229 = -x228;
    let x230 = k[26] * x189;
    let x231 = x193 * x230;
    let x232 = x194 * x229;
    let x233 = x189 * x230;
    let x234 = x232 - x233;
    let x235 = x193 * x229;
    let x236 = -x235;
    let x237 = x222 + x231;
    let x238 = x225 + x234;
    let x239 = x227 + x236;
    let x240 = k[25] * x237;
    let x241 = k[25] * x238;
    let x242 = k[25] * x239;
    let x243 = k[27] * x202;
    let x244 = k[28] * x204;
    let x245 = k[27] * x189;
    let x246 = k[28] * x193;
    let x247 = k[29] * x194;
    let x248 = x193 * x247;
    let x249 = x194 * x246;
    let x250 = x248 - x249;
    let x251 = x194 * x245;
    let x252 = x189 * x247;
    let x253 = x251 - x252;
    let x254 = x189 * x246;
    let x255 = x193 * x245;
    let x256 = x254 - x255;
    let x257 = x243 + x250;
    let x258 = x244 + x253;
    let x259 = -x193;
    let x260 = x64 * x189;
    let x261 = x63 * x194;
    let x262 = x260 + x261;
    let x263 = -x63;
    let x264 = x189 * x263;
    let x265 = x64 * x194;
    let x266 = x264 + x265;
    let x267 = x69 + x259;
    let x268 = -x204;
    let x269 = x64 * x202;
    let x270 = x202 * x263;
    let x271 = x69 * x266;
    let x272 = x269 + x271;
    let x273 = x69 * x262;
    let x274 = x270 - x273;
    let x275 = k[33] * x202;
    let x276 = k[33] * x194;
    let x277 = -x276;
    let x278 = k[33] * x189;
    let x279 = x193 * x278;
    let x280 = x194 * x277;
    let x281 = x189 * x278;
    let x282 = x280 - x281;
    let x283 = x193 * x277;
    let x284 = -x283;
    let x285 = x275 + x284;
    let x286 = x222 + x279;
    let x287 = x225 + x282;
    let x288 = x219 + x285;
    let x289 = -x287;
    let x290 = x64 * x286;
    let x291 = x63 * x288;
    let x292 = x290 + x291;
    let x293 = x263 * x286;
    let x294 = x64 * x288;
    let x295 = x293 + x294;
    let x296 = k[35] * x274;
    let x297 = k[35] * x272;
    let x298 = -x297;
    let x299 = x292 + x296;
    let x300 = x295 + x298;
    let x301 = k[35] * x266;
    let x302 = k[35] * x262;
    let x303 = -x302;
    let x304 = x267 * x303;
    let x305 = -x304;
    let x306 = x267 * x301;
    let x307 = x262 * x303;
    let x308 = x266 * x301;
    let x309 = x307 - x308;
    let x310 = x299 + x305;
    let x311 = x300 + x306;
    let x312 = x289 + x309;
    let x313 = k[34] * x310;
    let x314 = k[34] * x311;
    let x315 = k[34] * x312;
    let x316 = k[36] * x272;
    let x317 = k[37] * x274;
    let x318 = k[38] * x268;
    let x319 = k[36] * x262;
    let x320 = k[37] * x266;
    let x321 = k[38] * x267;
    let x322 = x266 * x321;
    let x323 = x267 * x320;
    let x324 = x322 - x323;
    let x325 = x267 * x319;
    let x326 = x262 * x321;
    let x327 = x325 - x326;
    let x328 = x262 * x320;
    let x329 = x266 * x319;
    let x330 = x328 - x329;
    let x331 = x316 + x324;
    let x332 = x317 + x327;
    let x333 = x318 + x330;
    let x334 = k[35] * x314;
    let x335 = -x334;
    let x336 = k[35] * x313;
    let x337 = x331 + x335;
    let x338 = x332 + x336;
    let x339 = x64 * x313;
    let x340 = x63 * x314;
    let x341 = x339 - x340;
    let x342 = x63 * x313;
    let x343 = x64 * x314;
    let x344 = x342 + x343;
    let x345 = -x315;
    let x346 = x64 * x337;
    let x347 = x63 * x338;
    let x348 = x346 - x347;
    let x349 = x63 * x337;
    let x350 = x64 * x338;
    let x351 = x349 + x350;
    let x352 = -x333;
    let x353 = k[33] * x344;
    let x354 = k[33] * x341;
    let x355 = -x354;
    let x356 = x348 + x353;
    let x357 = x351 + x355;
    let x358 = x240 + x341;
    let x359 = x241 + x345;
    let x360 = x242 + x344;
    let x361 = x257 + x356;
    let x362 = x258 + x352;
    let x363 = x256 + x357;
    let x364 = k[26] * x242;
    let x365 = k[26] * x240;
    let x366 = -x365;
    let x367 = x361 + x364;
    let x368 = x363 + x366;
    let x369 = x62 * x358;
    let x370 = x61 * x359;
    let x371 = x369 - x370;
    let x372 = x61 * x358;
    let x373 = x62 * x359;
    let x374 = x372 + x373;
    let x375 = x62 * x367;
    let x376 = x61 * x362;
    let x377 = x375 - x376;
    let x378 = x61 * x367;
    let x379 = x62 * x362;
    let x380 = x378 + x379;
    let x381 = k[24] * x360;
    let x382 = -x381;
    let x383 = k[24] * x374;
    let x384 = x380 + x382;
    let x385 = x368 + x383;
    let x386 = x168 + x371;
    let x387 = x169 + x374;
    let x388 = x170 + x360;
    let x389 = x185 + x377;
    let x390 = x186 + x384;
    let x391 = x184 + x385;
    let x392 = k[15] * x170;
    let x393 = -x392;
    let x394 = k[15] * x169;
    let x395 = x390 + x393;
    let x396 = x391 + x394;
    let x400 = x59 * x386;
    let x401 = x60 * x387;
    let x402 = x400 + x401;
    let x403 = x60 * x389;
    let x404 = x59 * x395;
    let x405 = x403 - x404;
    let x406 = x59 * x389;
    let x407 = x60 * x395;
    let x408 = x406 + x407;
    let x409 = k[13] * x388;
    let x410 = -x409;
    let x411 = k[13] * x402;
    let x412 = x408 + x410;
    let x413 = x396 + x411;
    let x417 = x113 + x405;
    let x418 = x114 + x412;
    let x419 = x112 + x413;
    let x420 = k[4] * x98;
    let x421 = -x420;
    let x422 = k[4] * x97;
    let x423 = x418 + x421;
    let x424 = x419 + x422;
    let x435 = x57 * x417;
    let x436 = x58 * x423;
    let x437 = x435 + x436;
    let x451 = x64 * x64;
    let x452 = x63 * x63;
    let x453 = x63 * x64;
    let x454 = k[39] * x451;
    let x456 = k[40] * x452;
    let x457 = x454 + x456;
    let x458 = k[39] * x452;
    let x459 = k[40] * x451;
    let x460 = x458 + x459;
    let x462 = x453 * k[46];
    let x464 = k[45] + x457;
    let x466 = k[45] + x460;
    let x469 = k[30] + x464;
    let x471 = k[31] + x466;
    let x472 = x61 * k[47];
    let x473 = -x472;
    let x474 = x62 * k[47];
    let x477 = k[24] * x473;
    let x478 = T::splat(2.0) * x477;
    let x479 = k[49] + x478;
    let x481 = x473 + k[50];
    let x482 = k[24] * x481;
    let x483 = x479 - x482;
    let x484 = x483 - x477;
    let x485 = k[24] * x474;
    let x486 = -x485;
    let x487 = x62 * x62;
    let x488 = x61 * x61;
    let x489 = x61 * x62;
    let x490 = x469 * x487;
    let x492 = k[48] * x488;
    let x493 = x490 + x492;
    let x494 = x469 * x488;
    let x495 = k[48] * x487;
    let x496 = x494 + x495;
    let x497 = x469 - k[48];
    let x498 = x489 * x497;
    let x500 = x62 * x462;
    let x501 = x61 * x462;
    let x502 = x484 + x493;
    let x503 = x486 + x498;
    let x504 = x479 + x496;
    let x505 = x471 + x479;
    let x507 = k[19] + x481;
    let x508 = k[20] + x502;
    let x509 = k[21] + x504;
    let x510 = k[22] + x505;
    let x511 = x60 * x507;
    let x512 = x59 * x474;
    let x513 = x511 - x512;
    let x514 = x59 * x507;
    let x515 = x60 * x474;
    let x516 = x514 + x515;
    let x519 = k[13] * x513;
    let x520 = T::splat(2.0) * x519;
    let x521 = k[51] + x520;
    let x523 = x513 + k[52];
    let x524 = k[13] * x523;
    let x525 = x521 - x524;
    let x526 = x525 - x519;
    let x527 = k[13] * x516;
    let x528 = -x527;
    let x529 = x60 * x60;
    let x530 = x59 * x59;
    let x531 = x59 * x60;
    let x532 = x508 * x529;
    let x533 = T::splat(2.0) * x531;
    let x534 = x503 * x533;
    let x535 = x532 - x534;
    let x536 = x509 * x530;
    let x537 = x535 + x536;
    let x538 = x508 * x530;
    let x539 = x534 + x538;
    let x540 = x509 * x529;
    let x541 = x539 + x540;
    let x542 = x508 - x509;
    let x543 = x531 * x542;
    let x544 = x529 - x530;
    let x545 = x503 * x544;
    let x546 = x543 + x545;
    let x547 = x60 * x500;
    let x548 = x59 * x501;
    let x549 = x547 - x548;
    let x550 = x59 * x500;
    let x551 = x60 * x501;
    let x552 = x550 + x551;
    let x553 = x526 + x537;
    let x554 = x528 + x546;
    let x555 = x521 + x541;
    let x556 = x510 + x521;
    let x559 = k[9] + x553;
    let x560 = k[10] + x555;
    let x561 = k[11] + x556;
    let x568 = x58 * x58;
    let x569 = x57 * x57;
    let x570 = x57 * x58;
    let x572 = T::splat(2.0) * x570;
    let x573 = x554 * x572;
    let x577 = x559 * x569;
    let x578 = x573 + x577;
    let x579 = x560 * x568;
    let x580 = x578 + x579;
    let x589 = x57 * x549;
    let x590 = x58 * x552;
    let x591 = x589 + x590;
    let x598 = k[1] + x580;
    let x605 = -x474;
    let x608 = x59 * x605;
    let x609 = x511 + x608;
    let x610 = k[13] * x609;
    let x611 = x510 + x610;
    let x620 = x62 * k[53];
    let x621 = x61 * k[53];
    let x622 = k[24] * x621;
    let x623 = x471 + x622;
    let x627 = x59 * x620;
    let x628 = x60 * x621;
    let x629 = x627 + x628;
    let x630 = k[13] * x629;
    let x631 = x623 + x630;
    let x640 = x61 * k[54];
    let x641 = -x640;
    let x642 = x62 * k[54];
    let x643 = x60 * x641;
    let x644 = x59 * x642;
    let x645 = x643 - x644;
    let x646 = x59 * x641;
    let x647 = x60 * x642;
    let x648 = x646 + x647;
    let x652 = x57 * x645;
    let x653 = x58 * x648;
    let x654 = x652 + x653;
    h[(0, 0)] = x598;
    h[(0, 1)] = x591;
    h[(0, 2)] = x591;
    h[(0, 3)] = x591;
    h[(0, 4)] = x654;
    h[(1, 0)] = x591;
    h[(1, 1)] = x561;
    h[(1, 2)] = x611;
    h[(1, 3)] = x631;
    h[(1, 4)] = T::splat(0.0);
    h[(2, 0)] = x591;
    h[(2, 1)] = x611;
    h[(2, 2)] = x510;
    h[(2, 3)] = x623;
    h[(2, 4)] = T::splat(0.0);
    h[(3, 0)] = x591;
    h[(3, 1)] = x631;
    h[(3, 2)] = x623;
    h[(3, 3)] = x471;
    h[(3, 4)] = T::splat(0.0);
    h[(4, 0)] = x654;
    h[(4, 1)] = T::splat(0.0);
    h[(4, 2)] = T::splat(0.0);
    h[(4, 3)] = T::splat(0.0);
    h[(4, 4)] = k[41];
    tau[0] = x437;
    tau[1] = x424;
    tau[2] = x396;
    tau[3] = x368;
    tau[4] = x333;
}

/// Generalized momentum (rotors included) into `p`, Cᵀ(q, q̇) q̇ into `ctqd` and g(q) into `g`, from the sines and cosines `sc` of θ + q, the velocities `qd` and the parameter
/// expressions `k`: 262 operations.
#[inline(always)]
pub fn momentum_terms<T: Real>(
    k: &[T; K],
    sc: &[(T, T); N],
    qd: &[T; N],
    p: &mut [T; 5], ctqd: &mut [T; 5], g: &mut [T; 5],
) {
    let x57 = sc[1].0;
    let x58 = sc[1].1;
    let x59 = sc[2].0;
    let x60 = sc[2].1;
    let x61 = sc[3].0;
    let x62 = sc[3].1;
    let x63 = sc[4].0;
    let x64 = sc[4].1;
    let x65 = qd[0];
    let x66 = qd[1];
    let x67 = qd[2];
    let x68 = qd[3];
    let x69 = qd[4];
    let x73 = k[0] * x65;
    let x74 = x57 * x65;
    let x76 = x58 * x65;
    let x84 = k[4] * x66;
    let x85 = k[4] * x76;
    let x86 = -x85;
    let x101 = k[5] * x74;
    let x102 = k[6] * x76;
    let x103 = k[7] * x66;
    let x115 = x60 * x74;
    let x116 = x59 * x76;
    let x117 = x115 + x116;
    let x118 = -x59;
    let x119 = x74 * x118;
    let x120 = x60 * x76;
    let x121 = x119 + x120;
    let x122 = x66 + x67;
    let x135 = k[13] * x66;
    let x136 = k[13] * x76;
    let x137 = -x136;
    let x156 = k[15] * x122;
    let x157 = k[15] * x121;
    let x158 = -x157;
    let x173 = k[16] * x117;
    let x174 = k[17] * x121;
    let x175 = k[18] * x122;
    let x187 = x62 * x117;
    let x188 = x61 * x121;
    let x189 = x187 + x188;
    let x190 = -x61;
    let x191 = x117 * x190;
    let x192 = x62 * x121;
    let x193 = x191 + x192;
    let x194 = x68 + x122;
    let x207 = k[24] * x122;
    let x208 = k[24] * x121;
    let x209 = -x208;
    let x228 = k[26] * x194;
    let x229 = -x228;
    let x230 = k[26] * x189;
    let x245 = k[27] * x189;
    let x246 = k[28] * x193;
    let x247 = k[29] * x194;
    let x259 = -x193;
    let x260 = x64 * x189;
    let x261 = x63 * x194;
    let x262 = x260 + x261;
    let x263 = -x63;
    let x264 = x189 * x263;
    let x265 = x64 * x194;
    let x266 = x264 + x265;
    let x267 = x69 + x259;
    let x276 = k[33] * x194;
    let x277 = -x276;
    let x278 = k[33] * x189;
    let x301 = k[35] * x266;
    let x302 = k[35] * x262;
    let x303 = -x302;
    let x319 = k[36] * x262;
    let x320 = k[37] * x266;
    let x321 = k[38] * x267;
    let x472 = x61 * k[47];
    let x473 = -x472;
    let x474 = x62 * k[47];
    let x481 = x473 + k[50];
    let x507 = k[19] + x481;
    let x511 = x60 * x507;
    let x512 = x59 * x474;
    let x513 = x511 - x512;
    let x514 = x59 * x507;
    let x515 = x60 * x474;
    let x516 = x514 + x515;
    let x523 = x513 + k[52];
    let x558 = k[8] + x523;
    let x655 = k[43] * x57;
    let x656 = k[43] * x58;
    let x657 = x59 * x135;
    let x658 = x60 * x135;
    let x659 = x60 * x655;
    let x660 = x59 * x656;
    let x661 = x659 + x660;
    let x662 = x118 * x655;
    let x663 = x60 * x656;
    let x664 = x662 + x663;
    let x665 = x207 + x658;
    let x666 = x137 + x209;
    let x667 = x62 * x657;
    let x668 = x61 * x665;
    let x669 = x667 + x668;
    let x670 = x190 * x657;
    let x671 = x62 * x665;
    let x672 = x670 + x671;
    let x673 = x62 * x661;
    let x674 = x61 * x664;
    let x675 = x673 + x674;
    let x679 = x277 + x669;
    let x680 = x278 + x666;
    let x681 = -x672;
    let x682 = x64 * x679;
    let x683 = x63 * x680;
    let x684 = x682 + x683;
    let x685 = x263 * x679;
    let x686 = x64 * x680;
    let x687 = x685 + x686;
    let x691 = x301 + x684;
    let x692 = x303 + x687;
    let x693 = k[34] * x691;
    let x694 = k[34] * x692;
    let x695 = k[34] * x681;
    let x696 = k[35] * x694;
    let x697 = -x696;
    let x698 = k[35] * x693;
    let x699 = x319 + x697;
    let x700 = x320 + x698;
    let x701 = k[42] * x69;
    let x702 = x321 + x701;
    let x703 = -x266;
    let x704 = x699 * x703;
    let x705 = x262 * x700;
    let x706 = x704 + x705;
    let x707 = -x687;
    let x708 = x693 * x707;
    let x709 = x684 * x694;
    let x710 = x708 + x709;
    let x711 = x706 + x710;
    let x712 = -x711;
    let x716 = x229 + x669;
    let x717 = x230 + x666;
    let x718 = k[25] * x716;
    let x719 = k[25] * x672;
    let x720 = k[25] * x717;
    let x721 = k[26] * x720;
    let x722 = k[26] * x718;
    let x723 = -x722;
    let x724 = x245 + x721;
    let x725 = x247 + x723;
    let x726 = x64 * x693;
    let x727 = x63 * x694;
    let x728 = x726 - x727;
    let x729 = x63 * x693;
    let x730 = x64 * x694;
    let x731 = x729 + x730;
    let x732 = -x695;
    let x733 = x718 + x728;
    let x734 = x719 + x732;
    let x735 = x720 + x731;
    let x736 = x64 * x699;
    let x737 = x63 * x700;
    let x738 = x736 - x737;
    let x739 = x63 * x699;
    let x740 = x64 * x700;
    let x741 = x739 + x740;
    let x742 = -x321;
    let x743 = k[33] * x731;
    let x744 = k[33] * x728;
    let x745 = -x744;
    let x746 = x738 + x743;
    let x747 = x741 + x745;
    let x748 = x724 + x746;
    let x749 = x246 + x742;
    let x750 = x725 + x747;
    let x751 = k[32] * x68;
    let x752 = x750 + x751;
    let x753 = x259 * x748;
    let x754 = x189 * x749;
    let x755 = x753 + x754;
    let x756 = x681 * x733;
    let x757 = x669 * x734;
    let x758 = x756 + x757;
    let x759 = x755 + x758;
    let x760 = -x759;
    let x761 = k[47] * x675;
    let x763 = x156 + x658;
    let x764 = x137 + x158;
    let x765 = k[14] * x657;
    let x766 = k[14] * x763;
    let x767 = k[14] * x764;
    let x768 = k[15] * x767;
    let x769 = -x768;
    let x770 = k[15] * x766;
    let x771 = x174 + x769;
    let x772 = x175 + x770;
    let x773 = x62 * x733;
    let x774 = x61 * x734;
    let x775 = x773 - x774;
    let x776 = x61 * x733;
    let x777 = x62 * x734;
    let x778 = x776 + x777;
    let x779 = x765 + x775;
    let x780 = x766 + x778;
    let x781 = x735 + x767;
    let x782 = x62 * x748;
    let x783 = x61 * x749;
    let x784 = x782 - x783;
    let x785 = x61 * x748;
    let x786 = x62 * x749;
    let x787 = x785 + x786;
    let x788 = k[24] * x735;
    let x789 = -x788;
    let x790 = k[24] * x778;
    let x791 = x787 + x789;
    let x792 = x750 + x790;
    let x793 = x173 + x784;
    let x794 = x771 + x791;
    let x795 = x772 + x792;
    let x796 = k[23] * x67;
    let x797 = x795 + x796;
    let x798 = -x121;
    let x799 = x793 * x798;
    let x800 = x117 * x794;
    let x801 = x799 + x800;
    let x802 = -x658;
    let x803 = x779 * x802;
    let x804 = x657 * x780;
    let x805 = x803 + x804;
    let x806 = x801 + x805;
    let x807 = -x806;
    let x808 = x507 * x664;
    let x809 = x474 * x661;
    let x810 = x808 - x809;
    let x811 = -x810;
    let x812 = k[3] * x84;
    let x813 = k[3] * x86;
    let x814 = k[4] * x813;
    let x815 = -x814;
    let x816 = k[4] * x812;
    let x817 = x102 + x815;
    let x818 = x103 + x816;
    let x822 = x59 * x779;
    let x823 = x60 * x780;
    let x824 = x822 + x823;
    let x827 = x60 * x793;
    let x828 = x59 * x794;
    let x829 = x827 - x828;
    let x830 = x59 * x793;
    let x831 = x60 * x794;
    let x832 = x830 + x831;
    let x833 = k[13] * x781;
    let x834 = -x833;
    let x835 = k[13] * x824;
    let x836 = x832 + x834;
    let x837 = x795 + x835;
    let x838 = x101 + x829;
    let x839 = x817 + x836;
    let x840 = x818 + x837;
    let x841 = k[12] * x66;
    let x842 = x840 + x841;
    let x843 = -x76;
    let x844 = x838 * x843;
    let x845 = x74 * x839;
    let x846 = x844 + x845;
    let x847 = -x846;
    let x848 = x558 * x656;
    let x849 = x516 * x655;
    let x850 = x848 - x849;
    let x851 = -x850;
    let x862 = x57 * x838;
    let x863 = x58 * x839;
    let x864 = x862 + x863;
    let x866 = x73 + x864;
    let x867 = k[2] * x65;
    let x868 = x866 + x867;
    p[0] = x868;
    p[1] = x842;
    p[2] = x797;
    p[3] = x752;
    p[4] = x702;
    ctqd[0] = T::splat(-0.0);
    ctqd[1] = x847;
    ctqd[2] = x807;
    ctqd[3] = x760;
    ctqd[4] = x712;
    g[0] = T::splat(-0.0);
    g[1] = x851;
    g[2] = x811;
    g[3] = x761;
    g[4] = T::splat(-0.0);
}
