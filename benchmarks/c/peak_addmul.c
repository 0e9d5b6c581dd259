#include <stdio.h>
#include <time.h>
#include <immintrin.h>
static double now(){struct timespec t;clock_gettime(CLOCK_THREAD_CPUTIME_ID,&t);return t.tv_sec+1e-9*t.tv_nsec;}
#define BODY(T, MUL, ADD) \
  a0=MUL(a0,m);a1=MUL(a1,m);a2=MUL(a2,m);a3=MUL(a3,m);a4=MUL(a4,m);a5=MUL(a5,m);a6=MUL(a6,m);a7=MUL(a7,m); \
  a0=ADD(a0,c);a1=ADD(a1,c);a2=ADD(a2,c);a3=ADD(a3,c);a4=ADD(a4,c);a5=ADD(a5,c);a6=ADD(a6,c);a7=ADD(a7,c);
int main(){
  long iters=20000000; double b512=1e9,b256=1e9,b128=1e9;
  for(int r=0;r<7;r++){
    { __m512d m=_mm512_set1_pd(0.9999999),c=_mm512_set1_pd(1e-9); __m512d a0=m,a1=c,a2=_mm512_set1_pd(2),a3=_mm512_set1_pd(3),a4=_mm512_set1_pd(4),a5=_mm512_set1_pd(5),a6=_mm512_set1_pd(6),a7=_mm512_set1_pd(7);
      double t=now(); for(long i=0;i<iters;i++){ BODY(__m512d,_mm512_mul_pd,_mm512_add_pd) __asm__ volatile("" : "+v"(a0),"+v"(a1),"+v"(a2),"+v"(a3),"+v"(a4),"+v"(a5),"+v"(a6),"+v"(a7)); } t=now()-t; if(t<b512)b512=t;
      a0=_mm512_add_pd(a0,a1);a2=_mm512_add_pd(a2,a3);a4=_mm512_add_pd(a4,a5);a6=_mm512_add_pd(a6,a7);a0=_mm512_add_pd(a0,a2);a4=_mm512_add_pd(a4,a6);a0=_mm512_add_pd(a0,a4); if(_mm512_reduce_add_pd(a0)==1.5)printf("x"); }
    { __m256d m=_mm256_set1_pd(0.9999999),c=_mm256_set1_pd(1e-9); __m256d a0=m,a1=c,a2=_mm256_set1_pd(2),a3=_mm256_set1_pd(3),a4=_mm256_set1_pd(4),a5=_mm256_set1_pd(5),a6=_mm256_set1_pd(6),a7=_mm256_set1_pd(7);
      double t=now(); for(long i=0;i<iters;i++){ BODY(__m256d,_mm256_mul_pd,_mm256_add_pd) __asm__ volatile("" : "+v"(a0),"+v"(a1),"+v"(a2),"+v"(a3),"+v"(a4),"+v"(a5),"+v"(a6),"+v"(a7)); } t=now()-t; if(t<b256)b256=t;
      double q[4]; _mm256_storeu_pd(q,_mm256_add_pd(a0,a7)); if(q[0]==1.5)printf("x"); }
    { double m=0.9999999,c=1e-9,a0=1,a1=2,a2=3,a3=4,a4=5,a5=6,a6=7,a7=8;
#define SMUL(x,y) ((x)*(y))
#define SADD(x,y) ((x)+(y))
      double t=now(); for(long i=0;i<iters;i++){ BODY(double,SMUL,SADD) __asm__ volatile("" : "+x"(a0),"+x"(a1),"+x"(a2),"+x"(a3),"+x"(a4),"+x"(a5),"+x"(a6),"+x"(a7)); } t=now()-t; if(t<b128)b128=t;
      if(a0+a7==1.5)printf("x"); }
  }
  double ops=iters*16.0;
  printf("zmm: %.3f ns/op %.1f Gflop/s\nymm: %.3f ns/op %.1f Gflop/s\nscalar: %.3f ns/op %.1f Gflop/s\n", b512/ops*1e9, ops*8/b512/1e9, b256/ops*1e9, ops*4/b256/1e9, b128/ops*1e9, ops/b128/1e9);
}
