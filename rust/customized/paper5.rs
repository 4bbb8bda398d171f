//! The customized model of `paper5`'s structure: generated, do not edit.
//!
//! Written by `customized::tests::generated_model_is_current` from the general kernels
//! (`FAULTARM_BLESS=1 cargo test --release generated_model_is_current` rewrites it). It
//! performs the operations of `rnea_at_rotations` (q̈ = 0) and `crba_at_rotations` that do
//! not involve a zero parameter, in their order: 474 per call, and 26 once
//! per model for the 47 parameter expressions it reads.

#![allow(clippy::all, unused_parens)]

use crate::dynamics::{KernelModel, MatN, VecN};
use crate::kinematics::Twist;
use crate::lanes::Real;

/// Joints of the structure.
pub const N: usize = 5;

/// Parameter expressions the per-call kernel reads.
pub const K: usize = 47;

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
    let x9 = km.joints[0].inertia_origin[(2, 2)];
    let x10 = km.joints[1].mass;
    let x11 = km.joints[1].com[0];
    let x12 = km.joints[1].inertia[(0, 0)];
    let x13 = km.joints[1].inertia[(1, 1)];
    let x14 = km.joints[1].inertia[(2, 2)];
    let x16 = km.joints[1].inertia_origin[(0, 0)];
    let x17 = km.joints[1].inertia_origin[(1, 1)];
    let x18 = km.joints[1].inertia_origin[(2, 2)];
    let x19 = km.joints[2].origin[0];
    let x20 = km.joints[2].mass;
    let x21 = km.joints[2].com[0];
    let x22 = km.joints[2].inertia[(0, 0)];
    let x23 = km.joints[2].inertia[(1, 1)];
    let x24 = km.joints[2].inertia[(2, 2)];
    let x25 = km.joints[2].first_moment[0];
    let x26 = km.joints[2].inertia_origin[(0, 0)];
    let x27 = km.joints[2].inertia_origin[(1, 1)];
    let x28 = km.joints[2].inertia_origin[(2, 2)];
    let x29 = km.joints[3].origin[0];
    let x30 = km.joints[3].mass;
    let x31 = km.joints[3].com[1];
    let x32 = km.joints[3].inertia[(0, 0)];
    let x33 = km.joints[3].inertia[(1, 1)];
    let x34 = km.joints[3].inertia[(2, 2)];
    let x35 = km.joints[3].first_moment[1];
    let x36 = km.joints[3].inertia_origin[(0, 0)];
    let x37 = km.joints[3].inertia_origin[(1, 1)];
    let x38 = km.joints[3].inertia_origin[(2, 2)];
    let x39 = km.joints[4].origin[1];
    let x40 = km.joints[4].mass;
    let x41 = km.joints[4].com[2];
    let x42 = km.joints[4].inertia[(0, 0)];
    let x43 = km.joints[4].inertia[(1, 1)];
    let x44 = km.joints[4].inertia[(2, 2)];
    let x45 = km.joints[4].first_moment[2];
    let x46 = km.joints[4].inertia_origin[(0, 0)];
    let x47 = km.joints[4].inertia_origin[(1, 1)];
    let x48 = km.joints[4].inertia_origin[(2, 2)];
    let x49 = km.gravity[2];
    let x65 = -x49;
    let x435 = -x45;
    let x436 = x39 * x39;
    let x437 = x40 * x436;
    let x438 = x39 * x435;
    let x439 = T::splat(2.0) * x438;
    let x440 = x437 + x439;
    let x441 = x39 * x40;
    let x442 = x435 + x441;
    let x443 = x39 * x442;
    let x444 = x440 - x443;
    let x445 = x444 - x438;
    let x456 = x46 - x47;
    let x460 = x48 + x445;
    let x462 = x30 + x40;
    let x463 = x35 + x442;
    let x465 = x37 + x460;
    let x470 = x29 * x29;
    let x471 = x462 * x470;
    let x475 = x29 * x462;
    let x501 = x20 + x462;
    let x512 = x19 * x19;
    let x513 = x501 * x512;
    let x517 = x19 * x501;
    let x614 = -x463;
    let x634 = -x48;
    [x9, x10, x11, x12, x13, x14, x16, x17, x18, x19, x20, x21, x22, x23, x24, x25, x26, x27, x28, x29, x30, x31, x32, x33, x34, x36, x38, x39, x40, x41, x42, x43, x44, x46, x47, x48, x65, x440, x456, x463, x465, x471, x475, x513, x517, x614, x634]
}

/// Bias torques C(q, q̇) q̇ + g(q) into `tau` and mass matrix H(q) into `h`, from the sines
/// and cosines `sc` of θ + q, the velocities `qd` and the parameter expressions `k`.
#[inline(always)]
pub fn bias_and_mass<T: Real>(
    k: &[T; K],
    sc: &[(T, T); N],
    qd: &[T; N],
    h: &mut MatN<T>,
    tau: &mut VecN<T>,
) {
    let x52 = sc[1].0;
    let x53 = sc[1].1;
    let x54 = sc[2].0;
    let x55 = sc[2].1;
    let x56 = sc[3].0;
    let x57 = sc[3].1;
    let x58 = sc[4].0;
    let x59 = sc[4].1;
    let x60 = qd[0];
    let x61 = qd[1];
    let x62 = qd[2];
    let x63 = qd[3];
    let x64 = qd[4];
    let x69 = x52 * x60;
    let x71 = x53 * x60;
    let x72 = x61 * x71;
    let x73 = x61 * x69;
    let x74 = -x73;
    let x75 = x52 * k[36];
    let x76 = x53 * k[36];
    let x77 = k[2] * x74;
    let x78 = -x77;
    let x79 = k[2] * x61;
    let x80 = k[2] * x71;
    let x81 = -x80;
    let x85 = x69 * x81;
    let x86 = -x85;
    let x87 = x69 * x79;
    let x89 = x76 + x86;
    let x90 = x78 + x87;
    let x92 = k[1] * x89;
    let x93 = k[1] * x90;
    let x94 = k[3] * x72;
    let x95 = k[4] * x74;
    let x96 = k[3] * x69;
    let x97 = k[4] * x71;
    let x98 = k[5] * x61;
    let x99 = x71 * x98;
    let x100 = x61 * x97;
    let x101 = x99 - x100;
    let x102 = x61 * x96;
    let x103 = x69 * x98;
    let x104 = x102 - x103;
    let x105 = x69 * x97;
    let x106 = x71 * x96;
    let x107 = x105 - x106;
    let x108 = x94 + x101;
    let x109 = x95 + x104;
    let x110 = x55 * x69;
    let x111 = x54 * x71;
    let x112 = x110 + x111;
    let x113 = -x54;
    let x114 = x69 * x113;
    let x115 = x55 * x71;
    let x116 = x114 + x115;
    let x117 = x61 + x62;
    let x118 = x55 * x72;
    let x119 = x54 * x74;
    let x120 = x118 + x119;
    let x121 = x72 * x113;
    let x122 = x55 * x74;
    let x123 = x121 + x122;
    let x124 = x62 * x116;
    let x125 = x120 + x124;
    let x126 = x62 * x112;
    let x127 = x123 - x126;
    let x128 = k[9] * x74;
    let x129 = -x128;
    let x130 = k[9] * x61;
    let x131 = k[9] * x71;
    let x132 = -x131;
    let x133 = x71 * x132;
    let x134 = x61 * x130;
    let x135 = x133 - x134;
    let x136 = x69 * x132;
    let x137 = -x136;
    let x138 = x69 * x130;
    let x139 = x129 + x138;
    let x140 = x75 + x135;
    let x141 = x76 + x137;
    let x142 = x55 * x140;
    let x143 = x54 * x141;
    let x144 = x142 + x143;
    let x145 = x113 * x140;
    let x146 = x55 * x141;
    let x147 = x145 + x146;
    let x148 = k[11] * x127;
    let x149 = -x148;
    let x150 = x139 + x149;
    let x151 = k[11] * x117;
    let x152 = k[11] * x116;
    let x153 = -x152;
    let x154 = x116 * x153;
    let x155 = x117 * x151;
    let x156 = x154 - x155;
    let x157 = x112 * x153;
    let x158 = -x157;
    let x159 = x112 * x151;
    let x160 = x144 + x156;
    let x161 = x147 + x158;
    let x162 = x150 + x159;
    let x163 = k[10] * x160;
    let x164 = k[10] * x161;
    let x165 = k[10] * x162;
    let x166 = k[12] * x125;
    let x167 = k[13] * x127;
    let x168 = k[12] * x112;
    let x169 = k[13] * x116;
    let x170 = k[14] * x117;
    let x171 = x116 * x170;
    let x172 = x117 * x169;
    let x173 = x171 - x172;
    let x174 = x117 * x168;
    let x175 = x112 * x170;
    let x176 = x174 - x175;
    let x177 = x112 * x169;
    let x178 = x116 * x168;
    let x179 = x177 - x178;
    let x180 = x166 + x173;
    let x181 = x167 + x176;
    let x182 = x57 * x112;
    let x183 = x56 * x116;
    let x184 = x182 + x183;
    let x185 = -x56;
    let x186 = x112 * x185;
    let x187 = x57 * x116;
    let x188 = x186 + x187;
    let x189 = x63 + x117;
    let x190 = x57 * x125;
    let x191 = x56 * x127;
    let x192 = x190 + x191;
    let x193 = x125 * x185;
    let x194 = x57 * x127;
    let x195 = x193 + x194;
    let x196 = x63 * x188;
    let x197 = x192 + x196;
    let x198 = x63 * x184;
    let x199 = x195 - x198;
    let x200 = k[19] * x127;
    let x201 = -x200;
    let x202 = k[19] * x117;
    let x203 = k[19] * x116;
    let x204 = -x203;
    let x205 = x116 * x204;
    let x206 = x117 * x202;
    let x207 = x205 - x206;
    let x208 = x112 * x204;
    let x209 = -x208;
    let x210 = x112 * x202;
    let x211 = x201 + x210;
    let x212 = x144 + x207;
    let x213 = x147 + x209;
    let x214 = x139 + x211;
    let x215 = x57 * x212;
    let x216 = x56 * x213;
    let x217 = x215 + x216;
    let x218 = x185 * x212;
    let x219 = x57 * x213;
    let x220 = x218 + x219;
    let x221 = k[21] * x197;
    let x222 = x214 + x221;
    let x223 = k[21] * x189;
    let x224 = -x223;
    let x225 = k[21] * x184;
    let x226 = x188 * x225;
    let x227 = x189 * x224;
    let x228 = x184 * x225;
    let x229 = x227 - x228;
    let x230 = x188 * x224;
    let x231 = -x230;
    let x232 = x217 + x226;
    let x233 = x220 + x229;
    let x234 = x222 + x231;
    let x235 = k[20] * x232;
    let x236 = k[20] * x233;
    let x237 = k[20] * x234;
    let x238 = k[22] * x197;
    let x239 = k[23] * x199;
    let x240 = k[22] * x184;
    let x241 = k[23] * x188;
    let x242 = k[24] * x189;
    let x243 = x188 * x242;
    let x244 = x189 * x241;
    let x245 = x243 - x244;
    let x246 = x189 * x240;
    let x247 = x184 * x242;
    let x248 = x246 - x247;
    let x249 = x184 * x241;
    let x250 = x188 * x240;
    let x251 = x249 - x250;
    let x252 = x238 + x245;
    let x253 = x239 + x248;
    let x254 = -x188;
    let x255 = x59 * x184;
    let x256 = x58 * x189;
    let x257 = x255 + x256;
    let x258 = -x58;
    let x259 = x184 * x258;
    let x260 = x59 * x189;
    let x261 = x259 + x260;
    let x262 = x64 + x254;
    let x263 = -x199;
    let x264 = x59 * x197;
    let x265 = x197 * x258;
    let x266 = x64 * x261;
    let x267 = x264 + x266;
    let x268 = x64 * x257;
    let x269 = x265 - x268;
    let x270 = k[27] * x197;
    let x271 = k[27] * x189;
    let x272 = -x271;
    let x273 = k[27] * x184;
    let x274 = x188 * x273;
    let x275 = x189 * x272;
    let x276 = x184 * x273;
    let x277 = x275 - x276;
    let x278 = x188 * x272;
    let x279 = -x278;
    let x280 = x270 + x279;
    let x281 = x217 + x274;
    let x282 = x220 + x277;
    let x283 = x214 + x280;
    let x284 = -x282;
    let x285 = x59 * x281;
    let x286 = x58 * x283;
    let x287 = x285 + x286;
    let x288 = x258 * x281;
    let x289 = x59 * x283;
    let x290 = x288 + x289;
    let x291 = k[29] * x269;
    let x292 = k[29] * x267;
    let x293 = -x292;
    let x294 = x287 + x291;
    let x295 = x290 + x293;
    let x296 = k[29] * x261;
    let x297 = k[29] * x257;
    let x298 = -x297;
    let x299 = x262 * x298;
    let x300 = -x299;
    let x301 = x262 * x296;
    let x302 = x257 * x298;
    let x303 = x261 * x296;
    let x304 = x302 - x303;
    let x305 = x294 + x300;
    let x306 = x295 + x301;
    let x307 = x284 + x304;
    let x308 = k[28] * x305;
    let x309 = k[28] * x306;
    let x310 = k[28] * x307;
    let x311 = k[30] * x267;
    let x312 = k[31] * x269;
    let x313 = k[32] * x263;
    let x314 = k[30] * x257;
    let x315 = k[31] * x261;
    let x316 = k[32] * x262;
    let x317 = x261 * x316;
    let x318 = x262 * x315;
    let x319 = x317 - x318;
    let x320 = x262 * x314;
    let x321 = x257 * x316;
    let x322 = x320 - x321;
    let x323 = x257 * x315;
    let x324 = x261 * x314;
    let x325 = x323 - x324;
    let x326 = x311 + x319;
    let x327 = x312 + x322;
    let x328 = x313 + x325;
    let x329 = k[29] * x309;
    let x330 = -x329;
    let x331 = k[29] * x308;
    let x332 = x326 + x330;
    let x333 = x327 + x331;
    let x334 = x59 * x308;
    let x335 = x58 * x309;
    let x336 = x334 - x335;
    let x337 = x58 * x308;
    let x338 = x59 * x309;
    let x339 = x337 + x338;
    let x340 = -x310;
    let x341 = x59 * x332;
    let x342 = x58 * x333;
    let x343 = x341 - x342;
    let x344 = x58 * x332;
    let x345 = x59 * x333;
    let x346 = x344 + x345;
    let x347 = -x328;
    let x348 = k[27] * x339;
    let x349 = k[27] * x336;
    let x350 = -x349;
    let x351 = x343 + x348;
    let x352 = x346 + x350;
    let x353 = x235 + x336;
    let x354 = x236 + x340;
    let x355 = x237 + x339;
    let x356 = x252 + x351;
    let x357 = x253 + x347;
    let x358 = x251 + x352;
    let x359 = k[21] * x237;
    let x360 = k[21] * x235;
    let x361 = -x360;
    let x362 = x356 + x359;
    let x363 = x358 + x361;
    let x364 = x57 * x353;
    let x365 = x56 * x354;
    let x366 = x364 - x365;
    let x367 = x56 * x353;
    let x368 = x57 * x354;
    let x369 = x367 + x368;
    let x370 = x57 * x362;
    let x371 = x56 * x357;
    let x372 = x370 - x371;
    let x373 = x56 * x362;
    let x374 = x57 * x357;
    let x375 = x373 + x374;
    let x376 = k[19] * x355;
    let x377 = -x376;
    let x378 = k[19] * x369;
    let x379 = x375 + x377;
    let x380 = x363 + x378;
    let x381 = x163 + x366;
    let x382 = x164 + x369;
    let x383 = x165 + x355;
    let x384 = x180 + x372;
    let x385 = x181 + x379;
    let x386 = x179 + x380;
    let x387 = k[11] * x165;
    let x388 = -x387;
    let x389 = k[11] * x164;
    let x390 = x385 + x388;
    let x391 = x386 + x389;
    let x395 = x54 * x381;
    let x396 = x55 * x382;
    let x397 = x395 + x396;
    let x398 = x55 * x384;
    let x399 = x54 * x390;
    let x400 = x398 - x399;
    let x401 = x54 * x384;
    let x402 = x55 * x390;
    let x403 = x401 + x402;
    let x404 = k[9] * x383;
    let x405 = -x404;
    let x406 = k[9] * x397;
    let x407 = x403 + x405;
    let x408 = x391 + x406;
    let x412 = x108 + x400;
    let x413 = x109 + x407;
    let x414 = x107 + x408;
    let x415 = k[2] * x93;
    let x416 = -x415;
    let x417 = k[2] * x92;
    let x418 = x413 + x416;
    let x419 = x414 + x417;
    let x430 = x52 * x412;
    let x431 = x53 * x418;
    let x432 = x430 + x431;
    let x446 = x59 * x59;
    let x447 = x58 * x58;
    let x448 = x58 * x59;
    let x449 = k[33] * x446;
    let x451 = k[34] * x447;
    let x452 = x449 + x451;
    let x453 = k[33] * x447;
    let x454 = k[34] * x446;
    let x455 = x453 + x454;
    let x457 = x448 * k[38];
    let x459 = k[37] + x452;
    let x461 = k[37] + x455;
    let x464 = k[25] + x459;
    let x466 = k[26] + x461;
    let x467 = x56 * k[39];
    let x468 = -x467;
    let x469 = x57 * k[39];
    let x472 = k[19] * x468;
    let x473 = T::splat(2.0) * x472;
    let x474 = k[41] + x473;
    let x476 = x468 + k[42];
    let x477 = k[19] * x476;
    let x478 = x474 - x477;
    let x479 = x478 - x472;
    let x480 = k[19] * x469;
    let x481 = -x480;
    let x482 = x57 * x57;
    let x483 = x56 * x56;
    let x484 = x56 * x57;
    let x485 = x464 * x482;
    let x487 = k[40] * x483;
    let x488 = x485 + x487;
    let x489 = x464 * x483;
    let x490 = k[40] * x482;
    let x491 = x489 + x490;
    let x492 = x464 - k[40];
    let x493 = x484 * x492;
    let x495 = x57 * x457;
    let x496 = x56 * x457;
    let x497 = x479 + x488;
    let x498 = x481 + x493;
    let x499 = x474 + x491;
    let x500 = x466 + x474;
    let x502 = k[15] + x476;
    let x503 = k[16] + x497;
    let x504 = k[17] + x499;
    let x505 = k[18] + x500;
    let x506 = x55 * x502;
    let x507 = x54 * x469;
    let x508 = x506 - x507;
    let x509 = x54 * x502;
    let x510 = x55 * x469;
    let x511 = x509 + x510;
    let x514 = k[9] * x508;
    let x515 = T::splat(2.0) * x514;
    let x516 = k[43] + x515;
    let x518 = x508 + k[44];
    let x519 = k[9] * x518;
    let x520 = x516 - x519;
    let x521 = x520 - x514;
    let x522 = k[9] * x511;
    let x523 = -x522;
    let x524 = x55 * x55;
    let x525 = x54 * x54;
    let x526 = x54 * x55;
    let x527 = x503 * x524;
    let x528 = T::splat(2.0) * x526;
    let x529 = x498 * x528;
    let x530 = x527 - x529;
    let x531 = x504 * x525;
    let x532 = x530 + x531;
    let x533 = x503 * x525;
    let x534 = x529 + x533;
    let x535 = x504 * x524;
    let x536 = x534 + x535;
    let x537 = x503 - x504;
    let x538 = x526 * x537;
    let x539 = x524 - x525;
    let x540 = x498 * x539;
    let x541 = x538 + x540;
    let x542 = x55 * x495;
    let x543 = x54 * x496;
    let x544 = x542 - x543;
    let x545 = x54 * x495;
    let x546 = x55 * x496;
    let x547 = x545 + x546;
    let x548 = x521 + x532;
    let x549 = x523 + x541;
    let x550 = x516 + x536;
    let x551 = x505 + x516;
    let x554 = k[6] + x548;
    let x555 = k[7] + x550;
    let x556 = k[8] + x551;
    let x563 = x53 * x53;
    let x564 = x52 * x52;
    let x565 = x52 * x53;
    let x567 = T::splat(2.0) * x565;
    let x568 = x549 * x567;
    let x572 = x554 * x564;
    let x573 = x568 + x572;
    let x574 = x555 * x563;
    let x575 = x573 + x574;
    let x584 = x52 * x544;
    let x585 = x53 * x547;
    let x586 = x584 + x585;
    let x593 = k[0] + x575;
    let x600 = -x469;
    let x603 = x54 * x600;
    let x604 = x506 + x603;
    let x605 = k[9] * x604;
    let x606 = x505 + x605;
    let x615 = x57 * k[45];
    let x616 = x56 * k[45];
    let x617 = k[19] * x616;
    let x618 = x466 + x617;
    let x622 = x54 * x615;
    let x623 = x55 * x616;
    let x624 = x622 + x623;
    let x625 = k[9] * x624;
    let x626 = x618 + x625;
    let x635 = x56 * k[46];
    let x636 = -x635;
    let x637 = x57 * k[46];
    let x638 = x55 * x636;
    let x639 = x54 * x637;
    let x640 = x638 - x639;
    let x641 = x54 * x636;
    let x642 = x55 * x637;
    let x643 = x641 + x642;
    let x647 = x52 * x640;
    let x648 = x53 * x643;
    let x649 = x647 + x648;
    h[(0, 0)] = x593;
    h[(0, 1)] = x586;
    h[(0, 2)] = x586;
    h[(0, 3)] = x586;
    h[(0, 4)] = x649;
    h[(1, 0)] = x586;
    h[(1, 1)] = x556;
    h[(1, 2)] = x606;
    h[(1, 3)] = x626;
    h[(1, 4)] = T::splat(0.0);
    h[(2, 0)] = x586;
    h[(2, 1)] = x606;
    h[(2, 2)] = x505;
    h[(2, 3)] = x618;
    h[(2, 4)] = T::splat(0.0);
    h[(3, 0)] = x586;
    h[(3, 1)] = x626;
    h[(3, 2)] = x618;
    h[(3, 3)] = x466;
    h[(3, 4)] = T::splat(0.0);
    h[(4, 0)] = x649;
    h[(4, 1)] = T::splat(0.0);
    h[(4, 2)] = T::splat(0.0);
    h[(4, 3)] = T::splat(0.0);
    h[(4, 4)] = k[35];
    tau[0] = x432;
    tau[1] = x419;
    tau[2] = x391;
    tau[3] = x363;
    tau[4] = x328;
}
